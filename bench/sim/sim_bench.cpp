// Benchmarks of the sim module (docs/sim.md reports the numbers).
//   sim_bench --benchmark_filter=Pipeline    full pipeline, ns per sensor-axis sample
//   sim_bench --benchmark_filter=Allan       Allan deviation at every octave tau
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/allan.hpp>
#include <gyroarray/sim/monte_carlo.hpp>
#include <gyroarray/sim/random.hpp>

using namespace gyroarray;

namespace {

geometry::SensorArray triads(int count, double sigma_dps) {
  const geometry::Platform ico = geometry::icosahedron();
  std::vector<geometry::Sensor> s;
  for (int f = 0; f < count; ++f)
    s.push_back(geometry::triad_on_face(ico, f, 0));
  return geometry::SensorArray(s, sigma_dps);
}

// The benchmark pipeline: white noise + bias walk + quantization + causal moving-average
// de-biasing + WLS fusion + streaming statistics, 10 triads at 100 Hz.
sim::SimOptions pipeline_options(std::int64_t trials, int threads, int window = 101) {
  sim::SimOptions o;
  o.rate_hz = 100.0;
  o.duration_s = 600.0;
  o.trials = trials;
  o.threads = threads;
  o.errors.bias_walk_dps_rt_s = 1e-4;
  o.quantization = sim::Quantization::kRound;
  o.bias_method = sim::BiasMethod::kMovingAverageCausal;
  o.window = window;
  // One trial per reduction chunk, so that 2 * threads trials keep every thread busy
  // (OpenMP shares out chunks; with the default 16 the 2-thread case ran on one core).
  o.trials_per_chunk = 1;
  return o;
}

void run_pipeline(benchmark::State& state, int threads, int window) {
  const std::int64_t trials = 2 * threads;
  const geometry::SensorArray array = triads(10, 0.04);
  const sim::MonteCarlo mc(array, pipeline_options(trials, threads, window));
  for (auto _ : state) {
    sim::TrialSet set = mc.run(0, trials);
    benchmark::DoNotOptimize(set);
  }
  const double samples = static_cast<double>(trials) * 60000.0 * array.rows();
  state.counters["ns_per_sample"] = benchmark::Counter(
      samples, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["ns_per_sample_core"] = benchmark::Counter(
      samples / threads,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["threads"] = threads;
}

void BM_Pipeline(benchmark::State& state) { run_pipeline(state, static_cast<int>(state.range(0)), 101); }
void BM_PipelineM1000(benchmark::State& state) {
  run_pipeline(state, static_cast<int>(state.range(0)), 1000);
}
// Wall time (ns_per_sample: the array's throughput; ns_per_sample_core: per core).
BENCHMARK(BM_Pipeline)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
// The same with the whole-command comparison's trailing average of M = 1000 points
// (scripts/bench_mc_numpy.py, issue 17): its ring of 1000 epochs (240 KB for 30 rows)
// lives in L2 where the M = 101 one fits in L1.
BENCHMARK(BM_PipelineM1000)->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond);
// Process CPU time of all threads: ns_per_sample is then the cost per core, independent
// of other load on the machine; equal for 1 and 2 threads means no parallel overhead.
BENCHMARK(BM_Pipeline)->Name("BM_PipelineCpu")->Arg(1)->Arg(2)->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

// The Philox round kernels this CPU can run (sim::detail::philox_kernels(): "avx512",
// "avx2", "portable"), each on batches of 256 counters in place; the engine uses the
// first. ns per counter (four 32-bit words).
void BM_PhiloxKernel(benchmark::State& state) {
  const std::vector<std::string> kernels = sim::detail::philox_kernels();
  const auto index = static_cast<std::size_t>(state.range(0));
  if (index >= kernels.size()) {
    state.SkipWithError("this CPU has fewer Philox kernels");
    return;
  }
  state.SetLabel(kernels[index]);
  constexpr std::size_t kN = 256;
  std::vector<std::uint32_t> w0(kN), w1(kN), w2(kN), w3(kN);
  for (std::size_t i = 0; i < kN; ++i) w0[i] = static_cast<std::uint32_t>(i);
  for (auto _ : state) {
    sim::detail::philox_batch(kernels[index], w0.data(), w1.data(), w2.data(), w3.data(), kN, {7, 9});
    benchmark::DoNotOptimize(w0.data());
  }
  state.counters["ns_per_counter"] = benchmark::Counter(
      static_cast<double>(kN), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PhiloxKernel)->DenseRange(0, 2);

void BM_Normals(benchmark::State& state) {
  std::vector<float> z(4096);
  std::uint64_t first = 0;
  for (auto _ : state) {
    sim::fill_normals({1, 2, 3}, first, z.size(), z.data());
    first += z.size();
    benchmark::DoNotOptimize(z.data());
  }
  state.counters["ns_per_normal"] = benchmark::Counter(
      static_cast<double>(z.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Normals);

// 30 streams (10 triads) of 256 epochs, interleaved: the Monte-Carlo engine's layout.
void BM_NormalsInterleaved(benchmark::State& state) {
  const std::size_t ns = 30, count = 256;
  std::vector<std::uint32_t> streams(ns);
  for (std::size_t s = 0; s < ns; ++s)
    streams[s] = sim::stream_id(sim::StreamKind::kWhite, static_cast<int>(s / 3), static_cast<int>(s % 3));
  const std::size_t ld = 32;  // padded to whole lane groups, as the engine does
  std::vector<float> z(ld * count);
  std::uint64_t first = 0;
  for (auto _ : state) {
    sim::fill_normals_interleaved(1, 2, streams.data(), ns, first, count, z.data(), ld);
    first += count;
    benchmark::DoNotOptimize(z.data());
  }
  state.counters["ns_per_normal"] = benchmark::Counter(
      static_cast<double>(ns * count),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_NormalsInterleaved);

void BM_AllanOctave(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> y(n);
  std::vector<float> z(1 << 16);
  for (std::size_t i = 0; i < n; i += z.size()) {
    const std::size_t k = std::min(z.size(), n - i);
    sim::fill_normals({7, 0, 1}, i, k, z.data());
    for (std::size_t j = 0; j < k; ++j) y[i + j] = 0.04 * z[j];
  }
  for (auto _ : state) {
    sim::AllanResult r = sim::allan_deviation(y, 100.0);
    benchmark::DoNotOptimize(r);
  }
  state.counters["samples"] = static_cast<double>(n);
}
BENCHMARK(BM_AllanOctave)->Arg(1000000)->Arg(100000000)->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
