// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// GridMapper: the crop -> input mapping of a whole crop, exact (map_exact) on a coarse grid
/// and interpolated inside the tiles where that is accurate enough (or, for a zoomed-out
/// pinhole crop of a double-sphere input, exact per pixel from the rows' rays).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <variant>
#include <vector>

#include "fishproj/warp/detail/cubic_rows.hpp"
#include "fishproj/warp/detail/map_exact.hpp"
#include "fishproj/warp/detail/ray_rows.hpp"

namespace fishproj {

/// How the warps evaluate the crop -> input mapping.
enum class MapMode {
  /// Exact mapping and its Jacobian on a coarse grid of tiles, interpolated inside each tile by
  /// the bicubic Hermite patch of its corners (values, first derivatives, and the cross
  /// derivative from differences of the first); each tile is checked against the exact mapping
  /// at its centre, and tiles that fail the check (MapOptions::max_error_px) or touch an
  /// invalid region are mapped exactly, pixel by pixel. A pinhole crop of a double-sphere
  /// input that zooms out (kPinholeRaysMinScale input pixels per crop pixel or more) has no grid:
  /// its rays are linear along a row, and every pixel is mapped exactly, in float
  /// (detail/ray_rows.hpp), which costs less there than the grid.
  kInterpolated,
  /// Every pixel mapped exactly (unproject, rotate, project).
  kExact,
};

/// Options of the crop -> input mapping, shared by make_warp_map() and warp_crop().
struct MapOptions {
  MapMode mode = MapMode::kInterpolated;
  /// Grid step in crop pixels (kInterpolated), >= 2; halved (down to 8) until every tile passes.
  int tile = 32;
  /// Largest accepted difference between patch and exact mapping at a tile's centre, in input
  /// pixels. The centre is where a patch's error peaks for smooth mappings; 0.01 keeps the
  /// measured error over whole crops under 0.05 px (tests/test_warp.cpp).
  double max_error_px = 0.01;
};

/// The zoom-out (input pixels per crop pixel at the crop centre) from which kInterpolated maps
/// a pinhole crop of a double-sphere input per pixel (see MapMode): below it the grid and its
/// cubics cost less than the per-pixel projection.
inline constexpr double kPinholeRaysMinScale = 3.0;

namespace detail {

/// \brief Crop -> input mapping of a `width` x `height` crop: the grid, its patches and the
/// rows, for any model pair. The models enter through map_points() only (GridMapper), so that
/// everything here, and the samplers that take a GridCore, is compiled once per scalar type and
/// not once per (crop model, input model) pair (121 of them for two AnyCameras).
///
/// Grid nodes sit at crop columns 0, tile, 2 tile, ..., width - 1 (and likewise for rows).
/// row() returns the mapping of one crop row, at an optional sub-pixel offset (for
/// supersampling); points beyond the outermost nodes are extrapolated from the edge tile.
template <class TScalar>
class GridCore {
 public:
  using T = TScalar;

  virtual ~GridCore() = default;

  int width() const { return width_; }
  int height() const { return height_; }
  /// The share of tiles that are interpolated (1 = all; 0 in kExact mode and for the rows of
  /// rays, which have no tiles).
  double interpolated_share() const;

  /// Input-image coordinates of crop points (u + du, v + dv), u = 0 .. width - 1, into x, y
  /// (width floats each); valid (width bytes, may be null) gets 1 where the mapping is valid.
  void row(int v, float* x, float* y, std::uint8_t* valid, T du = T(0), T dv = T(0)) const;

  /// Row v (no sub-pixel offset) as one cubic per 16-column group, giving the coordinates of
  /// row(v, ...) to the bit where eval_cubics() is the AVX-512 one; coefficients = null when
  /// the row has tiles mapped exactly or the grid step is not a multiple of 16. Valid until the
  /// next call of row() or row_cubics().
  RowCubics row_cubics(int v) const;

  /// Row v (no sub-pixel offset) as rays linear in u (a pinhole crop of a DS input mapped per
  /// pixel, see MapMode), giving the coordinates of row(v, ...) to the bit where ds_ray_row() is
  /// the AVX-512 one; null for every other mapping. Valid until the next call of row() or
  /// row_rays().
  const DsRayRow* row_rays(int v) const;

  /// Input pixels per crop pixel at the crop centre: sqrt |det J| of the mapping's Jacobian;
  /// 0 when the mapping is invalid there.
  T scale_at_center() const;

 protected:
  GridCore(const Eigen::Matrix<T, 3, 3>& R_cam_crop, int width, int height, bool exact)
      : R_cam_crop_(R_cam_crop), width_(width), height_(height), exact_(exact) {}
  GridCore(const GridCore&) = default;
  GridCore& operator=(const GridCore&) = default;

  /// The exact mapping of n crop points through the pair's models: map_exact() (jacobian and
  /// scratch may be null), and in float coordinates without Jacobians, the rows of exact
  /// spans (no Jacobian at compile time there: see map_exact()).
  virtual void map_points(int n, const T* u, const T* v, T* x, T* y, std::uint8_t* valid,
                          T* jacobian, MapExactScratch<T>* scratch) const = 0;
  virtual void map_points(int n, const T* u, const T* v, float* x, float* y, std::uint8_t* valid,
                          MapExactScratch<T>* scratch) const = 0;

  /// Maps the crop by rows of rays (a pinhole crop `pinhole` = [fx fy cx cy] of the DS input
  /// `ds` = [fx fy cx cy xi alpha] with its projection bound), with no grid.
  void use_rays(const T* pinhole, const T* ds, T ds_bound);
  /// Builds the grid (called once by the derived class's constructor: it maps points).
  void build_grid(const MapOptions& options);

  Eigen::Matrix<T, 3, 3> R_cam_crop_;

 private:
  /// Per node: value, d/du, d/dv, d2/dudv of x and of y (input pixels, crop pixel units).
  struct Node {
    T f[2], fu[2], fv[2], fuv[2];
  };
  static std::vector<int> node_positions(int size, int step);
  /// Fills ray_row_ for crop row vv at column offset du (rows of rays only).
  void ray_row(T vv, T du) const;
  void exact_span(int u0, int u1, T v, T du, float* x, float* y, std::uint8_t* valid) const;
  /// Evaluates the grid at this step and checks its tiles; false when a tile with valid
  /// corners failed its check.
  /// last: no finer grid follows (every tile is then checked, even after a failure).
  bool build(int step, double max_error_px, bool last);
  void cross_derivatives();
  bool check_tiles(double max_error_px, bool last);
  /// Checks the candidate tiles [first, last) of scratch_.ti / tj at their centres and marks
  /// them; true when all pass.
  bool check_candidates(std::size_t first, std::size_t last, T limit2);
  /// Fills poly_ with the patches of tile row j (when it holds another).
  void tile_row_poly(int j) const;
  /// The tile row holding crop row vv (the edge tiles extrapolate beyond the outer nodes).
  int tile_row_of(T vv) const;
  /// Fills row_poly_ with each tile's cubic in k along crop row vv of tile row j.
  void row_coefficients(int j, T vv) const;
  /// Fills group_tile_, tile_begin_, tile_end_ and row_smooth_ (the tables of row() and
  /// row_cubics()).
  void group_tables();
  /// The patch of tile (i, j) at the tile's centre, into (x, y).
  void centre(int i, int j, T& x, T& y) const;
  std::size_t node(int i, int j) const { return std::size_t(j) * nodes_u_.size() + i; }
  std::size_t tile(int i, int j) const { return std::size_t(j) * (nodes_u_.size() - 1) + i; }

  int width_, height_;
  bool exact_;
  bool rays_ = false;      ///< rows of rays, no grid
  T ray_pinhole_[4] = {};  ///< rows of rays: the pinhole crop's fx, fy, cx, cy
  mutable DsRayRow ray_row_;
  std::vector<int> nodes_u_, nodes_v_;
  std::vector<Node> nodes_;
  /// row()'s scratch, sized once (a mapper serves one thread). poly_: the patches of tile row
  /// poly_row_ re-expanded as bicubics in local pixel offsets (k = u - u_i, t = v - v_j), in
  /// float: coefficient q = (c * 4 + m) * 4 + n of k^m t^n for coordinate c, of tile i at
  /// poly_[q * tiles_u_ + i] (used for interpolated tiles only). row_poly_: each tile's cubic in k
  /// along the current row, coefficient c * 4 + m at row_poly_[(c * 4 + m) * tiles_u_ + i].
  /// column_: per node column, the value and d/du of x and y as cubics in t (see tile_row_poly()).
  std::size_t tiles_u_ = 0;
  mutable int poly_row_ = -1;
  mutable std::vector<float> poly_, row_poly_;
  mutable std::vector<T> column_;
  std::vector<T> inverse_width_;  ///< per tile: 1 / (u_{i+1} - u_i)
  std::vector<std::uint8_t> node_valid_;
  std::vector<std::uint8_t> tile_smooth_;  ///< per tile: 1 = interpolate, 0 = map exactly
  /// Per 16-column group: its tile (empty when groups straddle tiles); per tile: its columns
  /// [begin, end) (the first and last tiles also take those beyond their nodes); per tile row:
  /// 1 when all its tiles are interpolated.
  std::vector<int> group_tile_, tile_begin_, tile_end_;
  std::vector<int> row_tile_;  ///< per crop row: tile_row_of(v)
  std::vector<std::uint8_t> row_smooth_;
  /// The buffers of the build (grid refinements and tile checks) and of the exact spans of
  /// row(), kept so that a crop allocates them once.
  struct Scratch {
    MapExactScratch<T> map;
    std::vector<T> u, v, x, y, jacobian;
    std::vector<std::uint8_t> ok;
    std::vector<std::size_t> todo;
    std::vector<int> ti, tj;
  };
  mutable Scratch scratch_;
};

/// \brief The GridCore of one (output model, input model) pair, fixed at compile time: the
/// exact mapping, map_exact() with these models, is all it adds.
template <class Out, class In>
class GridMapper final : public GridCore<typename Out::Scalar> {
 public:
  using T = typename Out::Scalar;

  GridMapper(const Out& out, const Eigen::Matrix<T, 3, 3>& R_cam_crop, const In& in, int width,
             int height, const MapOptions& options);

 private:
  void map_points(int n, const T* u, const T* v, T* x, T* y, std::uint8_t* valid, T* jacobian,
                  MapExactScratch<T>* scratch) const override {
    map_exact(out_, this->R_cam_crop_, in_, n, u, v, x, y, valid, jacobian, scratch);
  }
  void map_points(int n, const T* u, const T* v, float* x, float* y, std::uint8_t* valid,
                  MapExactScratch<T>* scratch) const override {
    map_exact(out_, this->R_cam_crop_, in_, n, u, v, x, y, valid, nullptr, scratch);
  }

  Out out_;
  In in_;
};

/// Power-basis coefficients c0 + c1 x + c2 x^2 + c3 x^3 of the cubic with values f0, f1 and
/// derivatives d0, d1 at x = 0 and x = h, given r = 1 / h (linear in f0, f1, d0, d1).
template <class T>
std::array<T, 4> hermite_power(T f0, T f1, T d0, T d1, T r) {
  const T slope = (f1 - f0) * r;
  return {f0, d0, (T(3) * slope - T(2) * d0 - d1) * r, (d0 + d1 - T(2) * slope) * r * r};
}

// ---------------------------------------------------------------------------------------------

template <class TScalar>
std::vector<int> GridCore<TScalar>::node_positions(int size, int step) {
  std::vector<int> nodes;
  nodes.reserve(std::size_t(std::max(size, 0) / step + 2));
  for (int p = 0; p < size - 1; p += step) nodes.push_back(p);
  nodes.push_back(std::max(size - 1, 1));  // a 1-pixel crop still gets a tile of width 1
  return nodes;
}

template <class Out, class In>
GridMapper<Out, In>::GridMapper(const Out& out, const Eigen::Matrix<T, 3, 3>& R_cam_crop,
                                const In& in, int width, int height, const MapOptions& options)
    : GridCore<T>(R_cam_crop, width, height, options.mode == MapMode::kExact), out_(out), in_(in) {
  if constexpr (std::is_same_v<Out, Pinhole<T>> && std::is_same_v<In, DoubleSphere<T>>) {
    if (options.mode != MapMode::kExact && out_.params_valid() && in_.params_valid() &&
        double(this->scale_at_center()) >= kPinholeRaysMinScale) {
      this->use_rays(out_.params().data(), in_.params().data(), in_.projection_bound());
      return;
    }
  }
  this->build_grid(options);
}

template <class TScalar>
void GridCore<TScalar>::use_rays(const T* pinhole, const T* ds, T ds_bound) {
  rays_ = true;
  std::copy(pinhole, pinhole + 4, ray_pinhole_);
  ray_row_.fx = float(ds[0]);
  ray_row_.fy = float(ds[1]);
  ray_row_.cx = float(ds[2]);
  ray_row_.cy = float(ds[3]);
  ray_row_.xi = float(ds[4]);
  ray_row_.alpha = float(ds[5]);
  ray_row_.bound = float(ds_bound);
}

template <class TScalar>
void GridCore<TScalar>::build_grid(const MapOptions& options) {
  // Halve the step until every tile with valid corners passes its check (or the step is
  // kMinStep): the patch error falls with the fourth power of the step.
  constexpr int kMinStep = 8;
  int step = std::max(options.tile, 2);
  while (!build(step, options.max_error_px, step <= kMinStep) && step > kMinStep) {
    step = std::max(step / 2, kMinStep);
  }
  tiles_u_ = nodes_u_.size() - 1;
  poly_.assign(32 * tiles_u_, 0.f);
  row_poly_.assign(8 * tiles_u_, 0.f);
  column_.resize(16 * nodes_u_.size());
  inverse_width_.resize(tiles_u_);
  for (std::size_t i = 0; i < tiles_u_; ++i) {
    inverse_width_[i] = T(1) / T(nodes_u_[i + 1] - nodes_u_[i]);
  }
  group_tables();
}

template <class TScalar>
void GridCore<TScalar>::ray_row(T vv, T du) const {
  // The pinhole's unprojection of (u + du, vv) before normalising, ((u + du - cx) / fx,
  // (vv - cy) / fy, 1), rotated: a + u b.
  const T* k = ray_pinhole_;
  const Eigen::Matrix<T, 3, 1> a =
      R_cam_crop_ * Eigen::Matrix<T, 3, 1>((du - k[2]) / k[0], (vv - k[3]) / k[1], T(1));
  const Eigen::Matrix<T, 3, 1> b = R_cam_crop_.col(0) / k[0];
  for (int c = 0; c < 3; ++c) {
    ray_row_.a[c] = float(a[c]);
    ray_row_.b[c] = float(b[c]);
  }
}

template <class TScalar>
const DsRayRow* GridCore<TScalar>::row_rays(int v) const {
  if (!rays_) return nullptr;
  ray_row(T(v), T(0));
  return &ray_row_;
}

template <class TScalar>
void GridCore<TScalar>::group_tables() {
  const int nu = int(nodes_u_.size()), nv = int(nodes_v_.size());
  row_smooth_.assign(std::size_t(nv - 1), 0);
  row_tile_.resize(std::size_t(std::max(height_, 0)));
  // tile_row_of(v) for every row, by one walk down the nodes.
  for (int v = 0, j = 0; v < height_; ++v) {
    while (j + 2 < nv && nodes_v_[std::size_t(j) + 1] <= v) ++j;
    row_tile_[std::size_t(v)] = j;
  }
  for (int j = 0; j + 1 < nv; ++j) {
    bool smooth = true;
    for (int i = 0; i + 1 < nu; ++i) smooth = smooth && tile_smooth_[tile(i, j)];
    row_smooth_[std::size_t(j)] = smooth ? 1 : 0;
  }
  tile_begin_.resize(tiles_u_);
  tile_end_.resize(tiles_u_);
  for (int i = 0; i + 1 < nu; ++i) {
    tile_begin_[std::size_t(i)] = i == 0 ? 0 : nodes_u_[std::size_t(i)];
    tile_end_[std::size_t(i)] = i + 2 == nu ? width_ : nodes_u_[std::size_t(i) + 1];
  }
  group_tile_.clear();
  group_tile_.reserve(std::size_t(std::max(width_, 0) + 15) / 16);
  if (exact_) return;
  std::size_t i = 0;
  for (int u = 0; u < width_; u += 16) {
    while (u >= tile_end_[i]) ++i;
    if (std::min(u + 16, width_) > tile_end_[i]) {  // the group straddles two tiles
      group_tile_.clear();
      return;
    }
    group_tile_.push_back(int(i));
  }
}

template <class TScalar>
bool GridCore<TScalar>::build(int step, double max_error_px, bool last) {
  // The nodes this grid shares with the previous (coarser) one are kept, not mapped again.
  const std::vector<int> old_u = std::move(nodes_u_), old_v = std::move(nodes_v_);
  const std::vector<Node> old_nodes = std::move(nodes_);
  const std::vector<std::uint8_t> old_valid = std::move(node_valid_);
  nodes_u_ = node_positions(width_, step);
  nodes_v_ = node_positions(height_, step);
  const std::size_t nu = nodes_u_.size(), nv = nodes_v_.size();
  tile_smooth_.assign((nu - 1) * (nv - 1), 0);
  if (exact_) return true;
  // Index of each position in the previous grid's (ascending) positions, or -1.
  const auto previous = [](const std::vector<int>& from, const std::vector<int>& to) {
    std::vector<int> index(to.size(), -1);
    std::size_t k = 0;
    for (std::size_t i = 0; i < to.size(); ++i) {
      while (k < from.size() && from[k] < to[i]) ++k;
      if (k < from.size() && from[k] == to[i]) index[i] = int(k);
    }
    return index;
  };
  const std::vector<int> iu = previous(old_u, nodes_u_), iv = previous(old_v, nodes_v_);
  const std::size_t n = nu * nv;
  nodes_.resize(n);
  node_valid_.resize(n);
  Scratch& sc = scratch_;
  sc.todo.clear();
  sc.u.clear();
  sc.v.clear();
  sc.todo.reserve(n);
  sc.u.reserve(n);
  sc.v.reserve(n);
  for (std::size_t j = 0; j < nv; ++j) {
    for (std::size_t i = 0; i < nu; ++i) {
      const std::size_t k = node(int(i), int(j));
      if (iu[i] >= 0 && iv[j] >= 0) {
        const std::size_t from = std::size_t(iv[j]) * old_u.size() + std::size_t(iu[i]);
        nodes_[k] = old_nodes[from];
        node_valid_[k] = old_valid[from];
        continue;
      }
      sc.todo.push_back(k);
      sc.u.push_back(T(nodes_u_[i]));
      sc.v.push_back(T(nodes_v_[j]));
    }
  }
  const std::size_t m = sc.todo.size();
  sc.x.resize(m + 1);
  sc.y.resize(m + 1);
  sc.jacobian.resize(4 * m + 4);
  sc.ok.resize(m + 1);
  map_points(int(m), sc.u.data(), sc.v.data(), sc.x.data(), sc.y.data(), sc.ok.data(),
             sc.jacobian.data(), &sc.map);
  for (std::size_t q = 0; q < m; ++q) {
    Node& nd = nodes_[sc.todo[q]];
    nd.f[0] = sc.x[q];
    nd.f[1] = sc.y[q];
    nd.fu[0] = sc.jacobian[4 * q];
    nd.fv[0] = sc.jacobian[4 * q + 1];
    nd.fu[1] = sc.jacobian[4 * q + 2];
    nd.fv[1] = sc.jacobian[4 * q + 3];
    node_valid_[sc.todo[q]] = sc.ok[q];
  }
  cross_derivatives();
  return check_tiles(max_error_px, last);
}

template <class TScalar>
void GridCore<TScalar>::tile_row_poly(int j) const {
  if (poly_row_ == j) return;
  poly_row_ = j;
  const std::size_t nu = nodes_u_.size(), tiles = tiles_u_;
  const T rv = T(1) / T(nodes_v_[j + 1] - nodes_v_[j]);
  // Per node column, along t: the value F and d/du D of x and y as cubics in t, power n of
  // quantity q (F x, F y, D x, D y) at column_[(4 q + n) * nu + i].
  for (std::size_t i = 0; i < nu; ++i) {
    const Node& n0 = nodes_[node(int(i), j)];
    const Node& n1 = nodes_[node(int(i), j + 1)];
    for (std::size_t c = 0; c < 2; ++c) {
      const auto f = hermite_power(n0.f[c], n1.f[c], n0.fv[c], n1.fv[c], rv);
      const auto d = hermite_power(n0.fu[c], n1.fu[c], n0.fuv[c], n1.fuv[c], rv);
      for (std::size_t n = 0; n < 4; ++n) {
        column_[(4 * c + n) * nu + i] = f[n];
        column_[(4 * (2 + c) + n) * nu + i] = d[n];
      }
    }
  }
  // Along k, per tile, the cubic through F_l, F_r with slopes D_l, D_r, whose coefficients are
  // linear in them: applied to each power of t, every tile of the row at once (the tiles mapped
  // exactly get coefficients too, never used: their pixels are mapped over them).
  const T* width = inverse_width_.data();
  for (std::size_t c = 0; c < 2; ++c) {
    for (std::size_t n = 0; n < 4; ++n) {
      const T* F = column_.data() + (4 * c + n) * nu;
      const T* D = column_.data() + (4 * (2 + c) + n) * nu;
      // Power m of k at out[m * 4 * tiles + i].
      float* __restrict out0 = poly_.data() + (c * 16 + n) * tiles;
      float* __restrict out1 = out0 + 4 * tiles;
      float* __restrict out2 = out1 + 4 * tiles;
      float* __restrict out3 = out2 + 4 * tiles;
      for (std::size_t i = 0; i < tiles; ++i) {
        const auto b = hermite_power(F[i], F[i + 1], D[i], D[i + 1], width[i]);
        out0[i] = float(b[0]);
        out1[i] = float(b[1]);
        out2[i] = float(b[2]);
        out3[i] = float(b[3]);
      }
    }
  }
}

template <class TScalar>
void GridCore<TScalar>::cross_derivatives() {
  // d2/dudv from differences of the exact first derivatives: the mean of d(fu)/dv and
  // d(fv)/du, each central inside the grid and one-sided at its edges (0 where a neighbour is
  // invalid: such a node's tiles are mapped exactly anyway). Both coordinates and both
  // differences of a node at once: one 4-wide division (the same quotients as one by one).
  using Quad = Eigen::Array<T, 4, 1>;
  const int nu = int(nodes_u_.size()), nv = int(nodes_v_.size());
  for (int j = 0; j < nv; ++j) {
    const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, nv - 1);
    const T hv = T(nodes_v_[std::size_t(j1)] - nodes_v_[std::size_t(j0)]);
    for (int i = 0; i < nu; ++i) {
      const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, nu - 1);
      const T hu = T(nodes_u_[std::size_t(i1)] - nodes_u_[std::size_t(i0)]);
      const Node& below = nodes_[node(i, j0)];
      const Node& above = nodes_[node(i, j1)];
      const Node& left = nodes_[node(i0, j)];
      const Node& right = nodes_[node(i1, j)];
      const bool use_v = nv > 1 && node_valid_[node(i, j0)] && node_valid_[node(i, j1)];
      const bool use_u = nu > 1 && node_valid_[node(i0, j)] && node_valid_[node(i1, j)];
      const Quad difference(above.fu[0] - below.fu[0], above.fu[1] - below.fu[1],
                            right.fv[0] - left.fv[0], right.fv[1] - left.fv[1]);
      // An unused difference divides by 1 (its step may be 0) and is dropped.
      const Quad step(use_v ? hv : T(1), use_v ? hv : T(1), use_u ? hu : T(1), use_u ? hu : T(1));
      const Quad d = difference / step;
      const T a0 = use_v ? d[0] : T(0), a1 = use_v ? d[1] : T(0);
      const T b0 = use_u ? d[2] : T(0), b1 = use_u ? d[3] : T(0);
      Node& nd = nodes_[node(i, j)];
      nd.fuv[0] = (a0 + b0) / T(2);
      nd.fuv[1] = (a1 + b1) / T(2);
    }
  }
}

template <class TScalar>
void GridCore<TScalar>::centre(int i, int j, T& x, T& y) const {
  // The bicubic Hermite patch at s = t = 1/2, where the basis is h0 = h1 = 1/2 (values) and
  // g0 = -g1 = 1/8 (derivatives, times the tile's side).
  const T hu = T(nodes_u_[std::size_t(i) + 1] - nodes_u_[std::size_t(i)]);
  const T hv = T(nodes_v_[std::size_t(j) + 1] - nodes_v_[std::size_t(j)]);
  const Node& n00 = nodes_[node(i, j)];
  const Node& n10 = nodes_[node(i + 1, j)];
  const Node& n01 = nodes_[node(i, j + 1)];
  const Node& n11 = nodes_[node(i + 1, j + 1)];
  const T half(0.5), eighth(0.125);
  T r[2];
  for (int c = 0; c < 2; ++c) {
    // Along v on both vertical edges (value and d/du), then along u between them.
    const T fl = half * (n00.f[c] + n01.f[c]) + hv * eighth * (n00.fv[c] - n01.fv[c]);
    const T fr = half * (n10.f[c] + n11.f[c]) + hv * eighth * (n10.fv[c] - n11.fv[c]);
    const T dl = half * (n00.fu[c] + n01.fu[c]) + hv * eighth * (n00.fuv[c] - n01.fuv[c]);
    const T dr = half * (n10.fu[c] + n11.fu[c]) + hv * eighth * (n10.fuv[c] - n11.fuv[c]);
    r[c] = half * (fl + fr) + hu * eighth * (dl - dr);
  }
  x = r[0];
  y = r[1];
}

template <class TScalar>
bool GridCore<TScalar>::check_candidates(std::size_t first, std::size_t last, T limit2) {
  Scratch& sc = scratch_;
  const std::size_t n = last - first;
  sc.u.resize(n + 1);
  sc.v.resize(n + 1);
  sc.x.resize(n + 1);
  sc.y.resize(n + 1);
  sc.ok.resize(n + 1);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = std::size_t(sc.ti[first + k]), j = std::size_t(sc.tj[first + k]);
    sc.u[k] = T(nodes_u_[i] + nodes_u_[i + 1]) / T(2);
    sc.v[k] = T(nodes_v_[j] + nodes_v_[j + 1]) / T(2);
  }
  map_points(int(n), sc.u.data(), sc.v.data(), sc.x.data(), sc.y.data(), sc.ok.data(),
             static_cast<T*>(nullptr), &sc.map);
  bool all_pass = true;
  for (std::size_t k = 0; k < n; ++k) {
    const int i = sc.ti[first + k], j = sc.tj[first + k];
    T px, py;
    centre(i, j, px, py);
    const T dx = px - sc.x[k], dy = py - sc.y[k];  // squared distance: NaN fails
    const bool pass = (sc.ok[k] != 0) & (dx * dx + dy * dy <= limit2);
    tile_smooth_[tile(i, j)] = pass ? 1 : 0;
    all_pass = all_pass & pass;
  }
  return all_pass;
}

template <class TScalar>
bool GridCore<TScalar>::check_tiles(double max_error_px, bool last) {
  const int nu = int(nodes_u_.size()), nv = int(nodes_v_.size());
  // The tiles with valid corners, each checked at its centre. A grid that may still be
  // refined has its corner tiles and the middle one (where the mapping bends most, or at the
  // box) checked first, at the front of the list, and no further checks when one of them
  // fails.
  Scratch& sc = scratch_;
  sc.ti.clear();
  sc.tj.clear();
  sc.ti.reserve(std::size_t(nu - 1) * std::size_t(nv - 1));
  sc.tj.reserve(std::size_t(nu - 1) * std::size_t(nv - 1));
  std::size_t probes = 0;
  for (int j = 0; j + 1 < nv; ++j) {
    for (int i = 0; i + 1 < nu; ++i) {
      if (!(node_valid_[node(i, j)] && node_valid_[node(i + 1, j)] && node_valid_[node(i, j + 1)] &&
            node_valid_[node(i + 1, j + 1)])) {
        continue;
      }
      sc.ti.push_back(i);
      sc.tj.push_back(j);
      const bool edge_u = i == 0 || i == nu - 2, edge_v = j == 0 || j == nv - 2;
      const bool middle = i == (nu - 2) / 2 && j == (nv - 2) / 2;
      if (!last && ((edge_u && edge_v) || middle)) {
        std::swap(sc.ti[probes], sc.ti.back());
        std::swap(sc.tj[probes], sc.tj.back());
        ++probes;
      }
    }
  }
  const T limit2 = T(max_error_px) * T(max_error_px);
  if (probes > 0 && !check_candidates(0, probes, limit2)) return false;
  return check_candidates(probes, sc.ti.size(), limit2);
}

template <class TScalar>
double GridCore<TScalar>::interpolated_share() const {
  std::size_t n = 0;
  for (std::uint8_t s : tile_smooth_) n += s;
  return tile_smooth_.empty() ? 0.0 : double(n) / double(tile_smooth_.size());
}

template <class TScalar>
void GridCore<TScalar>::exact_span(int u0, int u1, T v, T du, float* x, float* y,
                                   std::uint8_t* valid) const {
  const std::size_t n = std::size_t(u1 - u0);
  Scratch& sc = scratch_;
  sc.u.resize(n);
  sc.v.assign(n, v);
  sc.ok.resize(n);
  for (std::size_t k = 0; k < n; ++k) sc.u[k] = T(u0 + int(k)) + du;
  map_points(int(n), sc.u.data(), sc.v.data(), x + u0, y + u0, sc.ok.data(), &sc.map);
  if (valid != nullptr) std::copy(sc.ok.begin(), sc.ok.end(), valid + u0);
}

template <class TScalar>
void GridCore<TScalar>::row(int v, float* __restrict x, float* __restrict y, std::uint8_t* valid,
                            T du, T dv) const {
  const T vv = T(v) + dv;
  if (exact_) {
    exact_span(0, width_, vv, du, x, y, valid);
    return;
  }
  if (rays_) {
    ray_row(vv, du);
    ds_ray_row(ray_row_, width_, x, y, valid);
    return;
  }
  const int j = tile_row_of(vv);
  row_coefficients(j, vv);
  // Every tile from its cubics, then the tiles mapped exactly over them.
  eval_cubics(row_poly_.data(), tiles_u_, tile_begin_.data(), tile_end_.data(), nodes_u_.data(),
              float(du), x, y);
  if (valid != nullptr) std::fill(valid, valid + width_, std::uint8_t(1));
  if (row_smooth_[std::size_t(j)]) return;
  for (std::size_t i = 0; i < tiles_u_; ++i) {
    if (!tile_smooth_[tile(int(i), j)] && tile_begin_[i] < tile_end_[i]) {
      exact_span(tile_begin_[i], tile_end_[i], vv, du, x, y, valid);
    }
  }
}

template <class TScalar>
int GridCore<TScalar>::tile_row_of(T vv) const {
  const int nv = int(nodes_v_.size());
  const int j =
      int(std::upper_bound(nodes_v_.begin(), nodes_v_.end(), int(std::floor(double(vv)))) -
          nodes_v_.begin()) -
      1;
  return std::clamp(j, 0, nv - 2);
}

template <class TScalar>
void GridCore<TScalar>::row_coefficients(int j, T vv) const {
  // Each tile's cubic in k along this row: its coefficients are cubics in t (Horner, every
  // tile at once).
  tile_row_poly(j);
  tile_cubics_at(poly_.data(), tiles_u_, float(vv - T(nodes_v_[j])), row_poly_.data());
}

template <class TScalar>
RowCubics GridCore<TScalar>::row_cubics(int v) const {
  if (group_tile_.empty()) return {};
  const int j = v >= 0 && v < height_ ? row_tile_[std::size_t(v)] : tile_row_of(T(v));
  if (!row_smooth_[std::size_t(j)]) return {};
  row_coefficients(j, T(v));
  return {row_poly_.data(), tiles_u_, group_tile_.data(), nodes_u_.data()};
}

template <class TScalar>
typename GridCore<TScalar>::T GridCore<TScalar>::scale_at_center() const {
  using std::abs;
  using std::sqrt;
  const T u = T(width_ - 1) / T(2), v = T(height_ - 1) / T(2);
  T x, y;
  std::uint8_t ok;
  T jacobian[4];
  map_points(1, &u, &v, &x, &y, &ok, jacobian, nullptr);
  return ok ? sqrt(abs(jacobian[0] * jacobian[3] - jacobian[1] * jacobian[2])) : T(0);
}

}  // namespace detail
}  // namespace fishproj
