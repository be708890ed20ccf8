// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The optimal assignment of rows to columns of a cost matrix with forbidden pairs (the
/// Hungarian method of Kuhn and Munkres, with potentials), for matching a frame's people to
/// tracks.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace fishproj {

/// \brief Assigns rows to distinct columns of `cost` (rows x columns, any shape): first as
/// many pairs as the allowed entries permit, then, among those assignments, the one of least
/// total cost. An entry that is not finite (infinity, NaN) is a forbidden pair.
///
/// Returns, for each row, its column, or -1 where it has none. O(n^2 m) for n = min(rows,
/// columns), m = max(rows, columns). The result depends only on the matrix: equal costs are
/// resolved by the algorithm's fixed order of rows and columns, never by anything else.
inline std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost);

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The Hungarian method with potentials for rows <= columns, every entry finite: the column of
/// each row (all assigned).
inline std::vector<int> hungarian_rows_le_cols(const Eigen::MatrixXd& a) {
  const int n = int(a.rows()), m = int(a.cols());
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based arrays; column 0 is the virtual start. p[j]: the row matched to column j.
  std::vector<double> u(std::size_t(n) + 1, 0.0), v(std::size_t(m) + 1, 0.0);
  std::vector<int> p(std::size_t(m) + 1, 0), way(std::size_t(m) + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(std::size_t(m) + 1, inf);
    std::vector<char> used(std::size_t(m) + 1, 0);
    do {
      used[std::size_t(j0)] = 1;
      const int i0 = p[std::size_t(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[std::size_t(j)]) continue;
        const double cur = a(i0 - 1, j - 1) - u[std::size_t(i0)] - v[std::size_t(j)];
        if (cur < minv[std::size_t(j)]) {
          minv[std::size_t(j)] = cur;
          way[std::size_t(j)] = j0;
        }
        if (minv[std::size_t(j)] < delta) {
          delta = minv[std::size_t(j)];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[std::size_t(j)]) {
          u[std::size_t(p[std::size_t(j)])] += delta;
          v[std::size_t(j)] -= delta;
        } else {
          minv[std::size_t(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[std::size_t(j0)] != 0);
    do {
      const int j1 = way[std::size_t(j0)];
      p[std::size_t(j0)] = p[std::size_t(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(std::size_t(n), -1);
  for (int j = 1; j <= m; ++j) {
    if (p[std::size_t(j)] != 0) row_to_col[std::size_t(p[std::size_t(j)] - 1)] = j - 1;
  }
  return row_to_col;
}

}  // namespace detail

inline std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost) {
  const Eigen::Index rows = cost.rows(), cols = cost.cols();
  std::vector<int> out(std::size_t(rows), -1);
  if (rows == 0 || cols == 0) return out;
  // A forbidden pair costs more than any assignment of allowed pairs: each one taken adds more
  // than the whole allowed cost could, so the fewest are taken, then the cost is least.
  double largest = 0;
  bool any_allowed = false;
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (std::isfinite(cost(i, j))) {
        largest = std::max(largest, std::abs(cost(i, j)));
        any_allowed = true;
      }
    }
  }
  if (!any_allowed) return out;
  const double n = double(std::min(rows, cols));
  const double forbidden = (2 * largest + 1) * (n + 1);
  Eigen::MatrixXd a(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      a(i, j) = std::isfinite(cost(i, j)) ? cost(i, j) : forbidden;
    }
  }
  std::vector<int> match;
  if (rows <= cols) {
    match = detail::hungarian_rows_le_cols(a);
    for (Eigen::Index i = 0; i < rows; ++i) out[std::size_t(i)] = match[std::size_t(i)];
  } else {
    match = detail::hungarian_rows_le_cols(a.transpose());
    for (Eigen::Index j = 0; j < cols; ++j) out[std::size_t(match[std::size_t(j)])] = int(j);
  }
  for (Eigen::Index i = 0; i < rows; ++i) {
    const int j = out[std::size_t(i)];
    if (j >= 0 && !std::isfinite(cost(i, j))) out[std::size_t(i)] = -1;
  }
  return out;
}

}  // namespace fishproj
