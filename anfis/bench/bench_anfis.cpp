// Cost per call of the probe-path inference on the host (Google Benchmark).
// Not a test: `bench_anfis` is built, not registered with ctest. The float
// operation counts per model size are in anfis/README.md; this gives the
// host time per call for the committed demo models and for clustered models
// of the sizes the SLF/SL-KF will use (R = 5 rules, N = 1..6 inputs).
#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "anfis/membership.hpp"
#include "anfis/sugeno.hpp"
#include "demo_err3.hpp"
#include "demo_sinc2d.hpp"

namespace {

// A clustered table (one MF per rule and input) with non-integer slopes.
template <std::size_t N, std::size_t R>
constexpr anfis::Table<N, N * R, R> clustered() {
  anfis::Table<N, N * R, R> t{};
  for (std::size_t j = 0; j < N; ++j) {
    t.in_min[j] = 0.0f;
    t.in_max[j] = 10.0f;
    for (std::size_t i = 0; i < R; ++i) {
      const std::size_t k = j * R + i;
      t.mf[k] = {static_cast<std::uint8_t>(j), 2.0f, 1.7f + 0.1f * static_cast<float>(i),
                 10.0f * static_cast<float>(i) / static_cast<float>(R)};
    }
  }
  t.antecedent = anfis::one_mf_per_rule<N, R>();
  for (std::size_t i = 0; i < R; ++i) {
    for (std::size_t j = 0; j < N; ++j) t.consequent[i][j] = 0.1f * static_cast<float>(i + j);
    t.consequent[i][N] = 1.0f;
  }
  t.fallback = 1.0f;
  return t;
}

// Inputs spread over (and a little beyond) the range, cycled.
template <std::size_t N>
std::array<std::array<float, N>, 64> inputs(float lo, float hi) {
  std::array<std::array<float, N>, 64> x{};
  std::uint32_t s = 12345u;
  for (auto& row : x) {
    for (float& v : row) {
      s = s * 1664525u + 1013904223u;
      v = lo + (hi - lo) * static_cast<float>(s >> 8) * (1.0f / 16777216.0f);
    }
  }
  return x;
}

template <typename ModelT>
void run(benchmark::State& state, const ModelT& m, float lo, float hi) {
  const auto x = inputs<ModelT::kInputs>(lo, hi);
  std::size_t k = 0;
  for (auto _ : state) {
    const anfis::Output o = m.evaluate(x[k++ & 63u]);
    benchmark::DoNotOptimize(o);
  }
  state.counters["mfs"] = static_cast<double>(ModelT::kMfs);
  state.counters["rules"] = static_cast<double>(ModelT::kRules);
}

void BM_Bell(benchmark::State& state) {
  float v = 0.37f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(anfis::bell_of_square(v, 2.3f));
    v = v * 1.0001f + 1e-6f;
    if (v > 100.0f) v = 0.37f;
  }
}
BENCHMARK(BM_Bell);

void BM_DemoSinc2d(benchmark::State& state) { run(state, anfis::models::demo_sinc2d, -10.0f, 10.0f); }
BENCHMARK(BM_DemoSinc2d);
void BM_DemoErr3(benchmark::State& state) { run(state, anfis::models::demo_err3, 0.0f, 10.0f); }
BENCHMARK(BM_DemoErr3);

constexpr anfis::Model kC1{clustered<1, 5>()};
constexpr anfis::Model kC2{clustered<2, 5>()};
constexpr anfis::Model kC3{clustered<3, 5>()};
constexpr anfis::Model kC4{clustered<4, 5>()};
constexpr anfis::Model kC6{clustered<6, 5>()};
static_assert(kC6.valid());
void BM_Cluster_N1_R5(benchmark::State& s) { run(s, kC1, -1.0f, 11.0f); }
void BM_Cluster_N2_R5(benchmark::State& s) { run(s, kC2, -1.0f, 11.0f); }
void BM_Cluster_N3_R5(benchmark::State& s) { run(s, kC3, -1.0f, 11.0f); }
void BM_Cluster_N4_R5(benchmark::State& s) { run(s, kC4, -1.0f, 11.0f); }
void BM_Cluster_N6_R5(benchmark::State& s) { run(s, kC6, -1.0f, 11.0f); }
BENCHMARK(BM_Cluster_N1_R5);
BENCHMARK(BM_Cluster_N2_R5);
BENCHMARK(BM_Cluster_N3_R5);
BENCHMARK(BM_Cluster_N4_R5);
BENCHMARK(BM_Cluster_N6_R5);

}  // namespace

BENCHMARK_MAIN();
