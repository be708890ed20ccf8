// Scalar projection throughput of each camera model (the batch functions and the peers are in
// bench_batch.cpp).
#include <benchmark/benchmark.h>

#include <fishproj/fishproj.hpp>
#include <random>
#include <vector>

#include "lenses.hpp"

namespace {

std::vector<Eigen::Vector3d> points_in_front(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(0.2, 2.0);
  std::vector<Eigen::Vector3d> points(n);
  for (auto& p : points) p = Eigen::Vector3d(xy(rng), xy(rng), z(rng));
  return points;
}

void BM_ScalarProjectDs(benchmark::State& state) {
  const auto cam = fishproj::examples::lens("mv_2p4mp_195").camera();
  const auto points = points_in_front(4096);
  Eigen::Vector2d uv, sum = Eigen::Vector2d::Zero();
  for (auto _ : state) {
    for (const auto& p : points) {
      cam.project(p, uv);
      sum += uv;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * int64_t(points.size()));
}
BENCHMARK(BM_ScalarProjectDs);

}  // namespace
