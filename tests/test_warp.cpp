// Warp maps and the fused warp: interpolated vs exact mapping, scene consistency across all
// input/output model pairs, map + remap == fused, the SIMD samplers == the portable one,
// anti-aliasing, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "lenses.hpp"
#include "scene.hpp"

namespace {

using fishproj::AnyCamera;
using fishproj::Box;
using fishproj::Image;
using fishproj::ImageView;
using fishproj::MapMode;
using fishproj::MapOptions;
using fishproj::Projection;
using fishproj::WarpOptions;

const fishproj::examples::Lens& big_lens() { return fishproj::examples::lens("mv_2p4mp_195"); }

/// Boxes on the 1920x1200 lens: the person of the benchmark (1 m away, near the right edge,
/// reaching past the image), one at the centre, one in the upper-left corner, one beside the
/// lens (centre ray about 95 deg off the axis).
std::vector<Box> big_lens_boxes() {
  const fishproj::examples::Room room;
  return {room.person_box(big_lens().camera()), Box{860, 500, 200, 300}, Box{40, 30, 260, 380},
          Box{1780, 450, 140, 300}};
}

/// Mapping error of kInterpolated against kExact over whole 256x256 crops, for every output
/// projection and box: the bound is 0.05 input pixels. Masks must agree except where
/// the exact point is within that distance of the image border.
TEST(WarpMap, InterpolatedMappingWithinBoundOfExact) {
  const auto ds = big_lens().camera();
  const Eigen::Vector2i size(big_lens().width, big_lens().height);
  MapOptions exact;
  exact.mode = MapMode::kExact;
  for (const Box& box : big_lens_boxes()) {
    for (Projection p : fishproj::kProjections) {
      const auto crop = fishproj::make_crop_camera(ds, size, box, p);
      const auto a = fishproj::make_warp_map(crop, ds, size);
      const auto e = fishproj::make_warp_map(crop, ds, size, exact);
      double worst = 0;
      int valid = 0;
      for (std::size_t i = 0; i < a.x.size(); ++i) {
        const bool va = a.x[i] != fishproj::kInvalidCoordinate;
        ASSERT_EQ(va, e.x[i] != fishproj::kInvalidCoordinate) << short_name(p) << " pixel " << i;
        if (!va) continue;
        ++valid;
        worst = std::max(worst, double(std::hypot(a.x[i] - e.x[i], a.y[i] - e.y[i])));
        if (a.valid[i] != e.valid[i]) {
          const double to_border =
              std::min({std::abs(e.x[i] + 0.5), std::abs(e.x[i] - size.x() + 0.5),
                        std::abs(e.y[i] + 0.5), std::abs(e.y[i] - size.y() + 0.5)});
          EXPECT_LT(to_border, 0.05) << short_name(p) << " pixel " << i;
        }
      }
      EXPECT_GT(valid, 256 * 256 / 2) << short_name(p);
      EXPECT_LT(worst, 0.05) << short_name(p) << " box x " << box.x;
    }
  }
}

/// Input cameras of every crop model on a 240x180 image, wide enough for their kind.
std::vector<AnyCamera<double>> small_inputs() {
  const double cx = 119.5, cy = 89.5;
  Eigen::Matrix<double, 6, 1> ds;
  ds << 74.0, 74.0, cx, cy, -0.172, 0.593;
  return {fishproj::Pinhole<double>(Eigen::Vector4d(110, 110, cx, cy)),
          fishproj::Equidistant<double>(Eigen::Vector4d(62, 62, cx, cy)),
          fishproj::DoubleSphere<double>(ds),
          fishproj::CentralCylindrical<double>(Eigen::Vector4d(62, 70, cx, cy)),
          fishproj::EquidistantCylindrical<double>(Eigen::Vector4d(62, 62, cx, cy))};
}

/// Per channel, the largest |second difference| along u plus along v, and the largest
/// |first difference|, of a float image over the pixels whose 3x3 neighbourhood is rendered
/// (alpha = 1).
void difference_bounds(const Image<float>& im, double& second, double& first) {
  second = first = 0;
  for (int r = 1; r + 1 < im.height(); ++r) {
    for (int c = 1; c + 1 < im.width(); ++c) {
      bool ok = true;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) ok = ok && im.at(c + dc, r + dr, 3) == 1.f;
      if (!ok) continue;
      for (int k = 0; k < 3; ++k) {
        const double duu = im.at(c + 1, r, k) - 2.0 * im.at(c, r, k) + im.at(c - 1, r, k);
        const double dvv = im.at(c, r + 1, k) - 2.0 * im.at(c, r, k) + im.at(c, r - 1, k);
        second = std::max(second, std::abs(duu) + std::abs(dvv));
        first = std::max(first, std::hypot(double(im.at(c + 1, r, k) - im.at(c, r, k)),
                                           double(im.at(c, r + 1, k) - im.at(c, r, k))));
      }
    }
  }
}

/// The smooth analytic scene rendered straight into the crop camera equals the warp of the
/// same scene rendered in the input camera, for every input/output pair of the five models,
/// three boxes and three orientations of the input camera in the world.
///
/// Bound: the warp samples the input rendering g bilinearly, whose error is at most
/// (max|g_uu| + max|g_vv|) / 8 (per pixel squared, input pixels), plus the mapping error
/// (< 0.05 px) times max|grad g|. Both are taken from differences of the rendering itself,
/// with a factor 2 for the difference-vs-derivative slack, plus 1e-5 for float rounding.
TEST(FusedWarp, SceneInCropEqualsWarpOfSceneInInput) {
  const fishproj::examples::SmoothSky sky(5.0);
  const std::vector<Box> boxes{Box{95, 60, 50, 60}, Box{20, 25, 45, 70}, Box{180, 100, 50, 55}};
  const std::vector<Eigen::Matrix3d> orientations{
      Eigen::Matrix3d::Identity(),
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
      Eigen::AngleAxisd(2.5, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix()};
  int compared_pairs = 0;
  for (const auto& input : small_inputs()) {
    for (const Eigen::Matrix3d& R_world_cam : orientations) {
      const Image<float> rendered =
          fishproj::examples::render<float>(sky, input, R_world_cam, 240, 180, 4);
      double second = 0, first = 0;
      difference_bounds(rendered, second, first);
      const double bound = 2 * (second / 8 + 0.05 * first) + 1e-5;
      ASSERT_LT(bound, 0.02) << "the scene is too busy for this test";
      for (const Box& box : boxes) {
        for (Projection p : fishproj::kProjections) {
          fishproj::CropOptions co;
          co.width = co.height = 40;
          const auto crop = fishproj::make_crop_camera(input, {240, 180}, box, p, co);
          const Image<float> warped = fishproj::warp_crop(rendered.view(), crop, input);
          const Image<float> direct = fishproj::examples::render<float>(
              sky, crop.camera, R_world_cam * crop.R_crop_cam.transpose(), 40, 40, 4);
          int compared = 0;
          for (int r = 0; r < 40; ++r) {
            for (int c = 0; c < 40; ++c) {
              // Only where all four taps were rendered (alpha 1) and the crop pixel is valid.
              if (warped.at(c, r, 3) != 1.f || direct.at(c, r, 3) != 1.f) continue;
              ++compared;
              for (int k = 0; k < 3; ++k) {
                ASSERT_NEAR(warped.at(c, r, k), direct.at(c, r, k), bound)
                    << input.name() << " -> " << short_name(p) << " box " << box.x << " pixel " << c
                    << "," << r;
              }
            }
          }
          EXPECT_GT(compared, 40 * 40 / 4) << input.name() << " -> " << short_name(p);
          ++compared_pairs;
        }
      }
    }
  }
  EXPECT_EQ(compared_pairs, 5 * 3 * 3 * 5);
}

/// A small rendering of the room through the big lens scaled down to 480x300.
fishproj::DoubleSphere<double> small_lens() {
  Eigen::Matrix<double, 6, 1> k = big_lens().params();
  k.head<4>() /= 4.0;
  k[2] = 239.5;
  k[3] = 149.5;
  return fishproj::DoubleSphere<double>(k);
}

template <class E>
Image<E> small_room(int channels) {
  return fishproj::examples::render<E>(fishproj::examples::Room(), small_lens(),
                                       Eigen::Matrix3d::Identity(), 480, 300, channels);
}

/// make_warp_map + remap and the fused warp give the same pixels, in both map modes, for
/// 8-bit 1/3/4 channels and float.
TEST(FusedWarp, MapPlusRemapEqualsFused) {
  const auto lens = small_lens();
  const Box box = fishproj::examples::Room().person_box(lens);
  const std::vector<Image<std::uint8_t>> sources{
      small_room<std::uint8_t>(1), small_room<std::uint8_t>(3), small_room<std::uint8_t>(4)};
  const Image<float> float_source = small_room<float>(3);
  for (MapMode mode : {MapMode::kInterpolated, MapMode::kExact}) {
    WarpOptions options;
    options.map.mode = mode;
    options.sample.border = {{10, 20, 30, 40}};
    for (Projection p : fishproj::kProjections) {
      const auto crop = fishproj::make_crop_camera(lens, {480, 300}, box, p);
      const auto map = fishproj::make_warp_map(crop, lens, {480, 300}, options.map);
      for (const Image<std::uint8_t>& src : sources) {
        const int channels = src.channels();
        Image<std::uint8_t> a(256, 256, channels), b(256, 256, channels);
        fishproj::remap(src.view(), map, a.view(), options.sample);
        fishproj::warp_crop(src.view(), crop, lens, b.view(), options);
        ASSERT_TRUE(std::equal(a.data(), a.data() + 256 * 256 * channels, b.data()))
            << short_name(p) << " channels " << channels;
      }
      Image<float> a(256, 256, 3), b(256, 256, 3);
      fishproj::remap(float_source.view(), map, a.view(), options.sample);
      fishproj::warp_crop(float_source.view(), crop, lens, b.view(), options);
      ASSERT_TRUE(std::equal(a.data(), a.data() + 256 * 256 * 3, b.data())) << short_name(p);
    }
  }
}

/// The fused warp evaluates rows of cubics inside the AVX-512 sampler where it can (grid steps
/// of 16 or 32, rows without exactly mapped tiles), and the rays of zoomed-out pinhole crops,
/// and maps the rest into row buffers: each way it equals make_warp_map() + remap() byte for
/// byte, for crop widths with and without a partial last 16-pixel step, for grid steps that
/// allow it and one that does not (8), and for boxes whose crops have invalid regions (beside
/// the lens, where tiles are mapped exactly).
TEST(FusedWarp, RowsOfCubicsEqualMappedRows) {
  const auto lens = big_lens().camera();
  const Eigen::Vector2i size(big_lens().width, big_lens().height);
  const Image<std::uint8_t> src3 = fishproj::examples::render<std::uint8_t>(
      fishproj::examples::Room(), lens, Eigen::Matrix3d::Identity(), size.x(), size.y(), 3);
  const Image<std::uint8_t> src4 = fishproj::examples::render<std::uint8_t>(
      fishproj::examples::Room(), lens, Eigen::Matrix3d::Identity(), size.x(), size.y(), 4);
  const bool avx512 = fishproj::detail::sampler_path<std::uint8_t>(3, true) ==
                      fishproj::detail::SamplerPath::kAvx512;
  int cubic_rows = 0, ray_rows = 0, mapped_rows = 0;
  for (const Box& box : big_lens_boxes()) {
    for (Projection p :
         {Projection::kPinhole, Projection::kDoubleSphere, Projection::kEquidistantCylindrical}) {
      for (const Eigen::Vector2i& crop_size :
           {Eigen::Vector2i(256, 256), Eigen::Vector2i(200, 120), Eigen::Vector2i(37, 19)}) {
        fishproj::CropOptions crop_options;
        crop_options.width = crop_size.x();
        crop_options.height = crop_size.y();
        const auto crop = fishproj::make_crop_camera(lens, size, box, p, crop_options);
        for (int tile : {32, 16, 8}) {
          WarpOptions options;
          options.map.tile = tile;
          options.sample.border = {{10, 20, 30, 40}};
          // How the fused warp takes the rows of this crop.
          fishproj::detail::visit_models(crop.camera, lens, [&](const auto& out, const auto& in) {
            const fishproj::detail::GridMapper mapper(out, crop.R_crop_cam.transpose(), in,
                                                      crop.width, crop.height, options.map);
            for (int v = 0; v < crop.height; ++v) {
              (mapper.row_cubics(v).coefficients != nullptr ? cubic_rows
               : mapper.row_rays(v) != nullptr              ? ray_rows
                                                            : mapped_rows) += 1;
            }
          });
          const auto map = fishproj::make_warp_map(crop, lens, size, options.map);
          for (const Image<std::uint8_t>* src : {&src3, &src4}) {
            const int channels = src->channels();
            Image<std::uint8_t> a(crop.width, crop.height, channels),
                b(crop.width, crop.height, channels);
            fishproj::remap(src->view(), map, a.view(), options.sample);
            fishproj::warp_crop(src->view(), crop, lens, b.view(), options);
            const std::size_t bytes = std::size_t(crop.width) * std::size_t(crop.height * channels);
            ASSERT_TRUE(std::equal(a.data(), a.data() + bytes, b.data()))
                << short_name(p) << " " << crop.width << "x" << crop.height << " tile " << tile
                << " channels " << channels;
          }
        }
      }
    }
  }
  // All three kinds of rows occur (the rows of cubics and of rays are sampled as such only on
  // AVX-512 CPUs).
  EXPECT_GT(cubic_rows, 0);
  EXPECT_GT(ray_rows, 0);
  EXPECT_GT(mapped_rows, 0);
  if (!avx512) {
    GTEST_SKIP() << "no AVX-512 (F, BW, VBMI) on this CPU: the rows of cubics and of rays are "
                    "mapped into row buffers, not sampled as such";
  }
}

/// A pinhole crop of a DS input that zooms out by kPinholeRaysMinScale or more is mapped per
/// pixel from its rays, with no grid; one that zooms out less keeps the grid. The rays' mapping
/// is within 0.002 input pixels of the exact (double) one, with the same validity: float
/// rounding of the ray and the projection, a few float ulps of coordinates up to 2^11 (one ulp
/// at 1024-2048 is 1.2e-4). The portable evaluation (CPUs without AVX-512) gives the same
/// validity and coordinates within the same bound. Crops: the person 1 m and 0.6 m from the
/// lens, a 145 deg wide pinhole crop looking 90 deg sideways (rays up to 162 deg off the axis, a
/// part of the crop outside the lens's domain) and, below the threshold, the person 3 m away.
TEST(WarpMap, ZoomedOutPinholeCropOfDsMapsRaysPerPixel) {
  const auto ds = big_lens().camera();
  const Eigen::Vector2i size(big_lens().width, big_lens().height);
  MapOptions exact;
  exact.mode = MapMode::kExact;
  const auto person = [&](double distance) {
    return fishproj::make_crop_camera(ds, size, fishproj::examples::Room(distance).person_box(ds),
                                      Projection::kPinhole);
  };
  fishproj::CropCamera<double> sideways;
  sideways.camera = fishproj::Pinhole<double>(Eigen::Vector4d(40, 40, 127.5, 127.5));
  sideways.R_crop_cam = fishproj::look_at(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0));
  sideways.width = sideways.height = 256;
  const std::vector<fishproj::CropCamera<double>> crops{person(1.0), person(0.6), sideways,
                                                        person(3.0)};
  const std::vector<bool> expect_rays{true, true, true, false};
  int invalid = 0;
  for (std::size_t c = 0; c < crops.size(); ++c) {
    const auto& crop = crops[c];
    const auto& pinhole = std::get<fishproj::Pinhole<double>>(crop.camera.variant());
    const fishproj::detail::GridMapper mapper(pinhole, crop.R_crop_cam.transpose(), ds, crop.width,
                                              crop.height, MapOptions{});
    ASSERT_EQ(mapper.scale_at_center() >= fishproj::kPinholeRaysMinScale, expect_rays[c])
        << "crop " << c << " scale " << mapper.scale_at_center();
    if (!expect_rays[c]) {
      EXPECT_EQ(mapper.row_rays(0), nullptr) << "crop " << c;
      EXPECT_EQ(mapper.interpolated_share(), 1.0) << "crop " << c;
      continue;
    }
    EXPECT_EQ(mapper.interpolated_share(), 0.0) << "crop " << c;
    const auto a = fishproj::make_warp_map(crop, ds, size);
    const auto e = fishproj::make_warp_map(crop, ds, size, exact);
    std::vector<float> x(256), y(256);
    std::vector<std::uint8_t> ok(256);
    for (int v = 0; v < crop.height; ++v) {
      const fishproj::detail::DsRayRow* row = mapper.row_rays(v);
      ASSERT_NE(row, nullptr) << "crop " << c << " row " << v;
      fishproj::detail::ds_ray_row_portable(*row, crop.width, x.data(), y.data(), ok.data());
      for (int u = 0; u < crop.width; ++u) {
        const std::size_t i = std::size_t(v) * 256 + std::size_t(u), k = std::size_t(u);
        const bool valid = e.x[i] != fishproj::kInvalidCoordinate;
        ASSERT_EQ(a.x[i] != fishproj::kInvalidCoordinate, valid) << "crop " << c << " pixel " << i;
        ASSERT_EQ(ok[k] != 0, valid) << "crop " << c << " pixel " << i;
        if (!valid) {
          ++invalid;
          continue;
        }
        ASSERT_LT(std::hypot(a.x[i] - e.x[i], a.y[i] - e.y[i]), 0.002) << "crop " << c;
        ASSERT_LT(std::hypot(x[k] - e.x[i], y[k] - e.y[i]), 0.002) << "crop " << c;
      }
    }
  }
  EXPECT_GT(invalid, 0);  // the sideways crop reaches past the lens's domain
}

/// Samples the points through every sampler path this CPU runs and expects the portable path's
/// bytes.
void expect_simd_paths_equal_portable(const ImageView<const std::uint8_t>& src,
                                      const std::vector<float>& x, const std::vector<float>& y) {
  using fishproj::detail::SamplerPath;
  const int n = int(x.size()), channels = src.channels;
  const std::uint8_t border[4] = {7, 77, 177, 250};
  std::vector<std::uint8_t> portable(std::size_t(n * channels)), simd(portable.size());
  fishproj::detail::sample_row(src, x.data(), y.data(), n, border, portable.data(),
                               SamplerPath::kPortable);
  const SamplerPath best = fishproj::detail::sampler_path<std::uint8_t>(channels, true);
  if (best == SamplerPath::kPortable) {
    GTEST_SKIP() << "this CPU has no AVX2: there is no SIMD sampler path to compare";
  }
  std::vector<SamplerPath> paths;  // what this CPU runs (an AVX-512 CPU also runs AVX2)
  if (best == SamplerPath::kAvx2 || best == SamplerPath::kAvx512)
    paths.push_back(SamplerPath::kAvx2);
  if (best == SamplerPath::kAvx512) paths.push_back(SamplerPath::kAvx512);
  for (SamplerPath path : paths) {
    // Whole spans, and prefixes whose lengths end a SIMD step early, on it, or just after it.
    for (int m : {n, 1, 15, 16, 17, 31, 32, 33, 47, 48, 49}) {
      if (m > n) continue;
      std::fill(simd.begin(), simd.end(), std::uint8_t(0));
      fishproj::detail::sample_row(src, x.data(), y.data(), m, border, simd.data(), path);
      for (int i = 0; i < m * channels; ++i) {
        ASSERT_EQ(portable[std::size_t(i)], simd[std::size_t(i)])
            << "path " << int(path) << " image " << src.width << "x" << src.height << "x"
            << channels << " span " << m << " point " << i / channels << " at "
            << x[std::size_t(i / channels)] << ", " << y[std::size_t(i / channels)];
      }
    }
    // The points as the rows of a map (the row loop that prefetches from the rows above).
    for (int width : {97, 16, 5}) {
      const int rows = n / width;
      if (rows < 1) continue;
      std::fill(simd.begin(), simd.end(), std::uint8_t(0));
      const ImageView<std::uint8_t> dst(simd.data(), width, rows, channels);
      if (!fishproj::detail::sample_map_rows(src, x.data(), y.data(), border, dst, path)) continue;
      for (int i = 0; i < width * rows * channels; ++i) {
        ASSERT_EQ(portable[std::size_t(i)], simd[std::size_t(i)])
            << "path " << int(path) << " rows of " << width << " point " << i / channels;
      }
    }
  }
}

/// Every sampler path this CPU runs gives the portable path's bytes, for coordinates inside,
/// across the border (blending with the border value), far outside, NaN, infinite and the
/// invalid marker, alone and mixed within one SIMD step, on an image with padded rows.
TEST(Sampler, SimdPathsEqualPortable) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int channels : {3, 4}) {
    const int w = 37, h = 23;
    const std::ptrdiff_t stride = w * channels + 5;
    std::vector<std::uint8_t> pixels(std::size_t(stride * h));
    for (auto& b : pixels) b = std::uint8_t(byte(rng));
    const ImageView<const std::uint8_t> src(pixels.data(), w, h, channels, stride);
    const int n = 4099;
    std::vector<float> x(n), y(n);
    std::uniform_real_distribution<float> inside_x(0, float(w - 1)), inside_y(0, float(h - 1));
    std::uniform_real_distribution<float> around(-3.f, 3.f), any(-1e9f, 1e9f);
    std::uniform_int_distribution<int> mixed_kind(0, 11);
    for (int i = 0; i < n; ++i) {
      // Runs of 16 points of one kind, so that all-inside runs take the SIMD fast path; in
      // runs of kind 12 every point takes one of the other kinds at random.
      int kind = (i / 16) % 16;
      if (kind == 12) kind = mixed_kind(rng);
      x[i] = inside_x(rng);
      y[i] = inside_y(rng);
      if (kind == 1) x[i] = around(rng);                 // left border
      if (kind == 2) x[i] = float(w - 1) + around(rng);  // right border
      if (kind == 3) y[i] = float(h - 1) + around(rng);  // bottom border, last row
      if (kind == 4) y[i] = around(rng);
      if (kind == 5) x[i] = any(rng);
      if (kind == 6) y[i] = std::numeric_limits<float>::quiet_NaN();
      if (kind == 7) x[i] = std::numeric_limits<float>::infinity();
      if (kind == 8) x[i] = y[i] = fishproj::kInvalidCoordinate;
      if (kind == 9) x[i] = std::round(x[i] * 32) / 32 + 1.f / 64;  // ties of the rounding
      // Just outside, so that runs wholly outside (border without a tap) meet runs with a
      // tap on the first row or column beyond the image.
      if (kind == 10) x[i] = -1.f - std::abs(around(rng));
      if (kind == 11) y[i] = float(h) - 0.1f + std::abs(around(rng));
    }
    expect_simd_paths_equal_portable(src, x, y);
  }
}

/// Images too small for the SIMD loads (a row shorter than 8 bytes, a single row) go through
/// the portable path: same bytes, and no read beyond the pixels (tightly allocated, so that the
/// sanitizer run sees any).
TEST(Sampler, TinyImagesEqualPortable) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int channels : {3, 4}) {
    for (int w = 1; w <= 4; ++w) {
      for (int h = 1; h <= 3; ++h) {
        std::vector<std::uint8_t> pixels(std::size_t(w * h * channels));
        for (auto& b : pixels) b = std::uint8_t(byte(rng));
        const ImageView<const std::uint8_t> src(pixels.data(), w, h, channels);
        std::uniform_real_distribution<float> cx(-1.5f, float(w) + 0.5f),
            cy(-1.5f, float(h) + 0.5f);
        std::vector<float> x(67), y(67);
        for (std::size_t i = 0; i < x.size(); ++i) {
          x[i] = cx(rng);
          y[i] = cy(rng);
        }
        expect_simd_paths_equal_portable(src, x, y);
      }
    }
  }
}

/// The 8-bit arithmetic by hand: weights from 1/32-pixel fractions, rounded result, border
/// taps; and the float path's exact bilinear value.
TEST(Sampler, BilinearArithmetic) {
  const std::uint8_t px[2 * 2] = {10, 200, 30, 100};
  const ImageView<const std::uint8_t> src(px, 2, 2, 1);
  const std::uint8_t border[1] = {0};
  const float x[3] = {0.25f, 0.5f, -0.5f}, y[3] = {0.75f, 0.f, 0.f};
  std::uint8_t out[3];
  fishproj::detail::sample_row(src, x, y, 3, border, out, fishproj::detail::SamplerPath::kPortable);
  // (10*24 + 200*8) * 8 + (30*24 + 100*8) * 24 = 51200 -> (51200 + 512) >> 10 = 50.
  EXPECT_EQ(out[0], 50);
  EXPECT_EQ(out[1], 105);  // (10 + 200) / 2
  EXPECT_EQ(out[2], 5);    // half the border (0), half pixel 10
  const float fp[4] = {10, 200, 30, 100};
  const ImageView<const float> fsrc(fp, 2, 2, 1);
  const float fborder[1] = {0};
  float fout[1];
  const float fx[1] = {0.3f}, fy[1] = {0.6f};
  fishproj::detail::sample_row(fsrc, fx, fy, 1, fborder, fout,
                               fishproj::detail::SamplerPath::kPortable);
  const double expect = 0.4 * (0.7 * 10 + 0.3 * 200) + 0.6 * (0.7 * 30 + 0.3 * 100);
  EXPECT_NEAR(fout[0], expect, 1e-4);  // float rounding of the 0.3 / 0.6 fractions
}

/// A crop that zooms out about 3x over a checkerboard: supersampling and the pyramid level come
/// closer to the box-filtered truth (the scene rendered in the crop with 8x8 rays per pixel)
/// than one sample per pixel.
TEST(FusedWarp, AntiAliasingReducesErrorWhenZoomingOut) {
  const auto lens = small_lens();
  const Eigen::Vector2i size(480, 300);
  const fishproj::examples::Room room;
  const Image<float> src = small_room<float>(3);
  fishproj::CropOptions co;
  co.width = co.height = 64;
  const auto crop =
      fishproj::make_crop_camera(lens, size, Box{150, 60, 200, 200}, Projection::kPinhole, co);
  const Image<float> truth = fishproj::examples::render<float>(
      room, crop.camera, crop.R_crop_cam.transpose(), 64, 64, 3, 8);
  const auto error = [&](fishproj::AntiAlias aa) {
    WarpOptions o;
    o.anti_alias = aa;
    const Image<float> out = fishproj::warp_crop(src.view(), crop, lens, o);
    double sum = 0;
    for (int i = 0; i < 64 * 64 * 3; ++i) sum += std::abs(out.data()[i] - truth.data()[i]);
    return sum / (64 * 64 * 3);
  };
  const double none = error(fishproj::AntiAlias::kNone);
  const double super = error(fishproj::AntiAlias::kSupersample);
  const double pyramid = error(fishproj::AntiAlias::kPyramid);
  EXPECT_LT(super, 0.6 * none);
  EXPECT_LT(pyramid, 0.8 * none);
}

fishproj::CropOptions small_crop(int side) {
  fishproj::CropOptions o;
  o.width = o.height = side;
  return o;
}

/// With a pyramid passed in, the result equals building it inside warp_crop; a crop that
/// zooms in picks level 0 and equals the plain warp.
TEST(FusedWarp, PyramidLevels) {
  const auto lens = small_lens();
  const Image<std::uint8_t> src = small_room<std::uint8_t>(3);
  const fishproj::ImagePyramid<std::uint8_t> pyramid(src.view(), 4);
  EXPECT_EQ(pyramid.levels(), 4);
  EXPECT_EQ(pyramid.level(1).width, 240);
  EXPECT_EQ(pyramid.level(3).height, 37);
  WarpOptions o;
  o.anti_alias = fishproj::AntiAlias::kPyramid;
  for (const Box& box : {Box{200, 100, 160, 160}, Box{220, 120, 20, 20}}) {
    const auto crop = fishproj::make_crop_camera(lens, {480, 300}, box, Projection::kDoubleSphere,
                                                 small_crop(64));
    Image<std::uint8_t> a(64, 64, 3), b(64, 64, 3), c(64, 64, 3);
    fishproj::warp_crop(src.view(), crop, lens, a.view(), o);
    fishproj::warp_crop(pyramid, crop, lens, b.view(), o);
    EXPECT_TRUE(std::equal(a.data(), a.data() + 64 * 64 * 3, b.data())) << box.width;
    if (box.width == 20) {
      fishproj::warp_crop(src.view(), crop, lens, c.view());
      EXPECT_TRUE(std::equal(a.data(), a.data() + 64 * 64 * 3, c.data()));
    }
  }
  // From a plain image warp_crop builds the level of the sampled part of the image only: at the
  // image's corners and edges, and at levels 1 to 3, the crop equals the whole pyramid's.
  o.max_pyramid_levels = pyramid.levels();
  for (const auto& [box, side] :
       {std::pair{Box{2, 3, 200, 180}, 32}, std::pair{Box{300, 140, 178, 158}, 24},
        std::pair{Box{150, 40, 120, 120}, 40}, std::pair{Box{0, 0, 479, 299}, 16}}) {
    const auto crop =
        fishproj::make_crop_camera(lens, {480, 300}, box, Projection::kPinhole, small_crop(side));
    Image<std::uint8_t> a(side, side, 3), b(side, side, 3);
    fishproj::warp_crop(src.view(), crop, lens, a.view(), o);
    fishproj::warp_crop(pyramid, crop, lens, b.view(), o);
    EXPECT_TRUE(std::equal(a.data(), a.data() + side * side * 3, b.data())) << box.x;
  }
}

/// Bad input gives std::invalid_argument naming the problem, never a crash.
TEST(FusedWarp, BadInputThrows) {
  const auto lens = small_lens();
  const Image<std::uint8_t> src = small_room<std::uint8_t>(3);
  const auto crop =
      fishproj::make_crop_camera(lens, {480, 300}, Box{200, 100, 80, 120}, Projection::kPinhole);
  Image<std::uint8_t> dst(256, 256, 3), dst1(256, 256, 1), small(255, 256, 3);
  const auto throws = [](auto&& f) { EXPECT_THROW(f(), std::invalid_argument); };
  throws([&] { fishproj::warp_crop(src.view(), crop, lens, dst1.view()); });   // channels
  throws([&] { fishproj::warp_crop(src.view(), crop, lens, small.view()); });  // size
  auto empty_crop = crop;
  empty_crop.width = 0;
  throws([&] { fishproj::warp_crop(src.view(), empty_crop, lens, dst.view()); });
  throws([&] { fishproj::make_warp_map(empty_crop, lens, {480, 300}); });
  throws([&] { fishproj::make_warp_map(crop, lens, {0, 300}); });
  ImageView<const std::uint8_t> bad = src.view();
  bad.data = nullptr;
  throws([&] { fishproj::warp_crop(bad, crop, lens, dst.view()); });
  bad = src.view();
  bad.stride = 480 * 3 - 1;
  throws([&] { fishproj::warp_crop(bad, crop, lens, dst.view()); });
  bad = src.view();
  bad.channels = 2;
  throws([&] { fishproj::warp_crop(bad, crop, lens, dst.view()); });
  bad = src.view();
  bad.width = 0;
  throws([&] { fishproj::warp_crop(bad, crop, lens, dst.view()); });
  fishproj::WarpMap map = fishproj::make_warp_map(crop, lens, {480, 300});
  map.x.pop_back();
  throws([&] { fishproj::remap(src.view(), map, dst.view()); });
  WarpOptions o;
  o.max_supersample = 0;
  throws([&] { fishproj::warp_crop(src.view(), crop, lens, dst.view(), o); });
  throws([] { Image<float>(0, 4, 3); });
  throws([] { Image<float>(4, 4, 2); });
  const ImageView<const std::uint8_t> view = src.view();
  throws([&] { fishproj::ImagePyramid<std::uint8_t>(view, 0); });
}

/// A crop whose every pixel maps outside the image or the models' domain gives the border
/// value everywhere, and a mask of zeros.
TEST(FusedWarp, OutsideIsBorder) {
  const auto lens = small_lens();
  const Image<std::uint8_t> src = small_room<std::uint8_t>(3);
  auto crop = fishproj::make_crop_camera(lens, {480, 300}, Box{200, 100, 80, 120},
                                         Projection::kEquidistantCylindrical);
  // Look straight back: a DS lens with xi < 0 cannot see there.
  crop.R_crop_cam = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto map = fishproj::make_warp_map(crop, lens, {480, 300});
  int on_image = 0;
  for (std::uint8_t m : map.valid) on_image += m != 0;
  WarpOptions o;
  o.sample.border = {{1, 2, 3, 4}};
  Image<std::uint8_t> out(256, 256, 3);
  fishproj::warp_crop(src.view(), crop, lens, out.view(), o);
  // Every ray of the crop is within about 40 deg of straight behind the lens, which this DS
  // lens cannot project (z > -0.58 |p| is its domain).
  EXPECT_EQ(on_image, 0);
  for (int i = 0; i < 256 * 256; ++i) {
    ASSERT_EQ(map.x[std::size_t(i)], fishproj::kInvalidCoordinate);
    ASSERT_EQ(out.data()[3 * i], 1);
    ASSERT_EQ(out.data()[3 * i + 1], 2);
    ASSERT_EQ(out.data()[3 * i + 2], 3);
  }
}

}  // namespace
