#!/usr/bin/env python3
"""Fits the polynomial coefficients of fishproj's vectorisable atan / sin / cos
(include/fishproj/camera/detail/simd_math.hpp) and prints them as C++.

Near-minimax relative-error fits by Lawson's iteratively reweighted least squares in 60-digit
arithmetic (mpmath), for float and for double:
  atan(a) = a + a s P(s),          s = a^2, a in [0, 1]
  sin(r)  = r + r s S(s),          s = r^2, r in [0, pi/4]
  cos(r)  = 1 - s / 2 + s^2 C(s),  s = r^2, r in [0, pi/4]
Run: python3 scripts/fit_simd_math.py  (needs mpmath; prints the coefficient block).
"""
import mpmath as mp

mp.mp.dps = 60


def lawson(target, weight, lo, hi, degree, nodes=400, iterations=60):
    """Coefficients c[0..degree] of sum c_k s^k minimising max |weight(s) (poly - target)|."""
    s = [lo + (hi - lo) * (1 - mp.cos(mp.pi * (j + mp.mpf(1) / 2) / nodes)) / 2
         for j in range(nodes)]
    t = [target(x) for x in s]
    w = [weight(x) for x in s]
    u = [mp.mpf(1)] * nodes
    coeffs = None
    for _ in range(iterations):
        n = degree + 1
        ata = mp.matrix(n, n)
        atb = mp.matrix(n, 1)
        for j in range(nodes):
            row = [w[j] * s[j] ** k for k in range(n)]
            for a in range(n):
                atb[a] += u[j] * row[a] * w[j] * t[j]
                for b in range(n):
                    ata[a, b] += u[j] * row[a] * row[b]
        coeffs = mp.lu_solve(ata, atb)
        err = [abs(w[j] * (mp.polyval(list(reversed(coeffs)), s[j]) - t[j])) for j in range(nodes)]
        total = sum(u[j] * err[j] for j in range(nodes))
        u = [u[j] * err[j] / total for j in range(nodes)]
    return [coeffs[k] for k in range(degree + 1)], max(err)


def fits():
    pi4 = mp.pi / 4

    def atan_p(s):
        a = mp.sqrt(s)
        return (mp.atan(a) - a) / (a * s) if s > 0 else mp.mpf(-1) / 3

    def atan_w(s):
        a = mp.sqrt(s)
        return a * s / mp.atan(a) if s > 0 else mp.mpf(0)

    def sin_s(s):
        r = mp.sqrt(s)
        return (mp.sin(r) - r) / (r * s) if s > 0 else mp.mpf(-1) / 6

    def sin_w(s):
        r = mp.sqrt(s)
        return r * s / mp.sin(r) if s > 0 else mp.mpf(0)

    def cos_c(s):
        r = mp.sqrt(s)
        return (mp.cos(r) - 1 + s / 2) / (s * s) if s > 0 else mp.mpf(1) / 24

    def cos_w(s):
        return s * s / mp.cos(mp.sqrt(s))

    # Degrees: the smallest whose fit error is far below half an ulp (2^-24 float, 2^-53 double).
    return {
        "float": [("kAtan", atan_p, atan_w, 1, 8), ("kSin", sin_s, sin_w, pi4 ** 2, 2),
                  ("kCos", cos_c, cos_w, pi4 ** 2, 2)],
        "double": [("kAtan", atan_p, atan_w, 1, 19), ("kSin", sin_s, sin_w, pi4 ** 2, 5),
                   ("kCos", cos_c, cos_w, pi4 ** 2, 5)],
    }


def main():
    for scalar, entries in fits().items():
        print(f"// {scalar}")
        for name, target, weight, hi, degree in entries:
            coeffs, err = lawson(target, weight, mp.mpf(0), hi, degree)
            digits = 9 if scalar == "float" else 17
            suffix = "f" if scalar == "float" else ""
            body = ", ".join(mp.nstr(c, digits, min_fixed=1, max_fixed=0) + suffix for c in coeffs)
            print(f"// {name}: max relative error of the fit {mp.nstr(err, 3)}")
            print(f"static constexpr {scalar} {name}[{len(coeffs)}] = {{{body}}};")


if __name__ == "__main__":
    main()
