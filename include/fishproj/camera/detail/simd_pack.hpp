// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// `Pack<T>`: one SIMD register of float or double as a value with the usual arithmetic
/// operators, so that the batch kernels read like the scalar models. It is a thin layer over
/// Eigen's packet functions (Eigen::internal::padd, pselect, ...), so it vectorises for
/// whatever target the consumer compiles for (SSE2, AVX, AVX-512, NEON) without asking for
/// -ffast-math, and it is never wider than what Eigen itself uses.
///
/// Two departures from Eigen's packet math, both to keep results equal to the scalar models:
///  - sqrt() is the correctly rounded hardware square root on x86. Eigen 3.4's psqrt is, with
///    EIGEN_FAST_MATH (its default), a reciprocal-sqrt estimate plus one Newton step for float
///    on SSE, AVX and AVX-512 and for double on AVX-512. Measured over 2^24..2^26 random
///    positive normal values (g++ 12, Eigen 3.4.0): up to 4 ulp off std::sqrt for float with
///    SSE2, AVX2 and AVX-512 and for double with AVX-512 (0 for double on SSE2 / AVX2, where
///    Eigen uses the hardware sqrt); and sqrt(inf) = NaN, denormals flushed to 0.
///  - Masks are packets whose lanes are all ones or all zeros, combined with &, |, ~.
///
/// Also here: loads and stores of interleaved coordinates (x0 y0 z0 x1 ...) into one packet
/// per coordinate, by two-source shuffles (__builtin_shufflevector) where the compiler has
/// them, by a copy through the stack elsewhere.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#if defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector) && defined(EIGEN_VECTORIZE_SSE2)
#define FISHPROJ_SIMD_SHUFFLE 1
#endif
#endif

namespace fishproj::detail::simd {

namespace ei = Eigen::internal;

template <class T>
using PacketOf = typename ei::packet_traits<T>::type;

/// True when Eigen vectorises T (float or double) for the target of this translation unit.
template <class T>
inline constexpr bool kVectorized = (std::is_same_v<T, float> ||
                                     std::is_same_v<T, double>)&&ei::packet_traits<T>::Vectorizable
                                    && (ei::unpacket_traits<PacketOf<T>>::size > 1);

/// A lane mask: each lane all ones (true) or all zeros (false).
template <class T>
struct Mask {
  PacketOf<T> p;

  friend Mask operator&(const Mask& a, const Mask& b) { return {ei::pand(a.p, b.p)}; }
  friend Mask operator|(const Mask& a, const Mask& b) { return {ei::por(a.p, b.p)}; }
  friend Mask operator^(const Mask& a, const Mask& b) { return {ei::pxor(a.p, b.p)}; }
  friend Mask operator~(const Mask& a) { return {ei::pandnot(ei::ptrue(a.p), a.p)}; }
  /// The mask with every lane set to b.
  static Mask all(bool b) {
    const PacketOf<T> zero = ei::pzero(PacketOf<T>());
    return {b ? ei::ptrue(zero) : zero};
  }
};

/// kSize lanes of T in one Eigen packet.
template <class T>
struct Pack {
  using Scalar = T;
  using Packet = PacketOf<T>;
  static constexpr int kSize = ei::unpacket_traits<Packet>::size;
  Packet p;

  Pack() = default;
  explicit Pack(const Packet& packet) : p(packet) {}
  /// Broadcast (implicit, so that `x * T(2)` and `T(1) - x` read as in scalar code).
  Pack(T s) : p(ei::pset1<Packet>(s)) {}  // NOLINT

  static Pack load(const T* from) { return Pack(ei::ploadu<Packet>(from)); }
  void store(T* to) const { ei::pstoreu(to, p); }

  friend Pack operator+(const Pack& a, const Pack& b) { return Pack(ei::padd(a.p, b.p)); }
  friend Pack operator-(const Pack& a, const Pack& b) { return Pack(ei::psub(a.p, b.p)); }
  friend Pack operator*(const Pack& a, const Pack& b) { return Pack(ei::pmul(a.p, b.p)); }
  friend Pack operator/(const Pack& a, const Pack& b) { return Pack(ei::pdiv(a.p, b.p)); }
  friend Pack operator-(const Pack& a) { return Pack(ei::pnegate(a.p)); }
  friend Mask<T> operator<(const Pack& a, const Pack& b) { return {ei::pcmp_lt(a.p, b.p)}; }
  friend Mask<T> operator<=(const Pack& a, const Pack& b) { return {ei::pcmp_le(a.p, b.p)}; }
  friend Mask<T> operator>(const Pack& a, const Pack& b) { return {ei::pcmp_lt(b.p, a.p)}; }
  friend Mask<T> operator>=(const Pack& a, const Pack& b) { return {ei::pcmp_le(b.p, a.p)}; }
  friend Mask<T> operator==(const Pack& a, const Pack& b) { return {ei::pcmp_eq(a.p, b.p)}; }
};

/// m ? a : b, lane by lane.
template <class T>
inline Pack<T> select(const Mask<T>& m, const Pack<T>& a, const Pack<T>& b) {
  return Pack<T>(ei::pselect(m.p, a.p, b.p));
}

template <class T>
inline Pack<T> abs(const Pack<T>& a) {
  return Pack<T>(ei::pabs(a.p));
}

/// |x| < inf: false for NaN and +-inf, as std::isfinite.
template <class T>
inline Mask<T> isfinite(const Pack<T>& x) {
  return abs(x) < Pack<T>(std::numeric_limits<T>::infinity());
}

/// x != x.
template <class T>
inline Mask<T> isnan(const Pack<T>& x) {
  return ~(x == x);
}

/// |mag| with the sign bit of sgn, as std::copysign.
template <class T>
inline Pack<T> copysign(const Pack<T>& mag, const Pack<T>& sgn) {
  const PacketOf<T> sign_bit = ei::pset1<PacketOf<T>>(T(-0.0));
  return Pack<T>(ei::por(ei::pabs(mag.p), ei::pand(sgn.p, sign_bit)));
}

/// The lanes whose sign bit is set (-0 included, as std::signbit).
template <class T>
inline Mask<T> signbit(const Pack<T>& x) {
  return copysign(Pack<T>(T(1)), x) < Pack<T>(T(0));
}

/// True when any lane of m is set.
template <class T>
inline bool any(const Mask<T>& m) {
  using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
  alignas(64) T lanes[Pack<T>::kSize];
  ei::pstoreu(lanes, m.p);
  Bits acc = 0;
  for (int i = 0; i < Pack<T>::kSize; ++i) {
    Bits b;
    std::memcpy(&b, &lanes[i], sizeof(b));
    acc |= b;
  }
  return acc != 0;
}

/// The correctly rounded square root (std::sqrt lane by lane); see the file comment.
template <class T>
inline Pack<T> sqrt(const Pack<T>& x) {
  // Dispatch on the packet's width (naming the packet types as template arguments would
  // drop their vector attributes).
  constexpr bool kFloat = std::is_same_v<T, float>;
  constexpr std::size_t kBytes = sizeof(PacketOf<T>);
#if defined(EIGEN_VECTORIZE_AVX512)
  if constexpr (kBytes == 64) {
    // The zero-masked forms with every lane selected: GCC 12 warns about the
    // _mm512_undefined_ps() that the plain _mm512_sqrt_ps passes (-Wmaybe-uninitialized).
    if constexpr (kFloat) return Pack<T>(_mm512_maskz_sqrt_ps(__mmask16(0xffff), x.p));
    if constexpr (!kFloat) return Pack<T>(_mm512_maskz_sqrt_pd(__mmask8(0xff), x.p));
  }
#endif
#if defined(EIGEN_VECTORIZE_AVX)
  if constexpr (kBytes == 32) {
    if constexpr (kFloat) return Pack<T>(_mm256_sqrt_ps(x.p));
    if constexpr (!kFloat) return Pack<T>(_mm256_sqrt_pd(x.p));
  }
#endif
#if defined(EIGEN_VECTORIZE_SSE2)
  if constexpr (kBytes == 16) {
    if constexpr (kFloat) return Pack<T>(_mm_sqrt_ps(x.p));
    if constexpr (!kFloat) return Pack<T>(_mm_sqrt_pd(x.p));
  }
#endif
  // Other targets: Eigen's own (exact on AArch64 NEON).
  return Pack<T>(ei::psqrt(x.p));
}

/// Round to the nearest integer (ties to even) for |x| < 2^(digits - 2), by adding and
/// subtracting 1.5 * 2^(digits - 1); no SSE4.1 rounding instruction needed.
template <class T>
inline Pack<T> round_small(const Pack<T>& x) {
  const T magic = T(1.5) * T(std::uint64_t(1) << (std::numeric_limits<T>::digits - 1));
  return (x + Pack<T>(magic)) - Pack<T>(magic);
}

// ---------------------------------------------------------------------------------------------
// Interleaved loads and stores: K coordinates per point, kSize points per packet.

#if defined(FISHPROJ_SIMD_SHUFFLE)
namespace shuffle {

/// Lane J of component C of N points stored point by point sits at 3 J + C (or 2 J + C):
/// gather the lanes that lie in the first two registers, then the rest from the third.
template <class P, int N, int C, int... J>
inline P deinterleave3(const P& a, const P& b, const P& c, std::integer_sequence<int, J...>) {
  const P ab = __builtin_shufflevector(a, b, (3 * J + C < 2 * N ? 3 * J + C : 0)...);
  return __builtin_shufflevector(ab, c, (3 * J + C < 2 * N ? J : N + 3 * J + C - 2 * N)...);
}

template <class P, int N, int C, int... J>
inline P deinterleave2(const P& a, const P& b, std::integer_sequence<int, J...>) {
  return __builtin_shufflevector(a, b, (2 * J + C)...);
}

/// Output block B (lanes B N .. B N + N - 1 of the interleaved array) of two components.
template <class P, int N, int B, int... J>
inline P interleave2(const P& u, const P& v, std::integer_sequence<int, J...>) {
  return __builtin_shufflevector(u, v,
                                 ((B * N + J) % 2 == 0 ? (B * N + J) / 2 : N + (B * N + J) / 2)...);
}

/// Output block B of three components: x and y first, then z.
template <class P, int N, int B, int... J>
inline P interleave3(const P& x, const P& y, const P& z, std::integer_sequence<int, J...>) {
  const P xy = __builtin_shufflevector(
      x, y,
      ((B * N + J) % 3 == 0 ? (B * N + J) / 3
                            : ((B * N + J) % 3 == 1 ? N + (B * N + J) / 3 : 0))...);
  return __builtin_shufflevector(xy, z, ((B * N + J) % 3 == 2 ? N + (B * N + J) / 3 : J)...);
}

}  // namespace shuffle
#endif

/// Loads K coordinates of kSize points from `from` (point i at from + i * stride).
template <int K, class T>
inline void load_interleaved(const T* from, Eigen::Index stride, Pack<T> (&out)[std::size_t(K)]) {
  constexpr int N = Pack<T>::kSize;
#if defined(FISHPROJ_SIMD_SHUFFLE)
  if (stride == K) {
    using P = PacketOf<T>;
    const auto lanes = std::make_integer_sequence<int, N>();
    if constexpr (K == 3) {
      const P a = ei::ploadu<P>(from), b = ei::ploadu<P>(from + N), c = ei::ploadu<P>(from + 2 * N);
      out[0] = Pack<T>(shuffle::deinterleave3<P, N, 0>(a, b, c, lanes));
      out[1] = Pack<T>(shuffle::deinterleave3<P, N, 1>(a, b, c, lanes));
      out[2] = Pack<T>(shuffle::deinterleave3<P, N, 2>(a, b, c, lanes));
      return;
    } else if constexpr (K == 2) {
      const P a = ei::ploadu<P>(from), b = ei::ploadu<P>(from + N);
      out[0] = Pack<T>(shuffle::deinterleave2<P, N, 0>(a, b, lanes));
      out[1] = Pack<T>(shuffle::deinterleave2<P, N, 1>(a, b, lanes));
      return;
    }
  }
#endif
  alignas(64) T soa[std::size_t(K)][std::size_t(N)];
  for (int i = 0; i < N; ++i) {
    for (int c = 0; c < K; ++c) soa[c][i] = from[i * stride + c];
  }
  for (int c = 0; c < K; ++c) out[c] = Pack<T>::load(soa[c]);
}

/// Stores K coordinates of kSize points to `to` (point i at to + i * stride).
template <int K, class T>
inline void store_interleaved(const Pack<T> (&in)[std::size_t(K)], T* to, Eigen::Index stride) {
  constexpr int N = Pack<T>::kSize;
#if defined(FISHPROJ_SIMD_SHUFFLE)
  if (stride == K) {
    using P = PacketOf<T>;
    const auto lanes = std::make_integer_sequence<int, N>();
    if constexpr (K == 2) {
      ei::pstoreu(to, shuffle::interleave2<P, N, 0>(in[0].p, in[1].p, lanes));
      ei::pstoreu(to + N, shuffle::interleave2<P, N, 1>(in[0].p, in[1].p, lanes));
      return;
    } else if constexpr (K == 3) {
      ei::pstoreu(to, shuffle::interleave3<P, N, 0>(in[0].p, in[1].p, in[2].p, lanes));
      ei::pstoreu(to + N, shuffle::interleave3<P, N, 1>(in[0].p, in[1].p, in[2].p, lanes));
      ei::pstoreu(to + 2 * N, shuffle::interleave3<P, N, 2>(in[0].p, in[1].p, in[2].p, lanes));
      return;
    }
  }
#endif
  alignas(64) T soa[std::size_t(K)][std::size_t(N)];
  for (int c = 0; c < K; ++c) in[c].store(soa[c]);
  for (int i = 0; i < N; ++i) {
    for (int c = 0; c < K; ++c) to[i * stride + c] = soa[c][i];
  }
}

/// valid[i] = lane i of m, for the first `count` lanes.
template <class T>
inline void store_mask(const Mask<T>& m, bool* valid, int count) {
  alignas(64) T lanes[Pack<T>::kSize];
  ei::pstoreu(lanes, ei::pand(m.p, ei::pset1<PacketOf<T>>(T(1))));
  for (int i = 0; i < count; ++i) valid[i] = lanes[i] != T(0);
}

}  // namespace fishproj::detail::simd
