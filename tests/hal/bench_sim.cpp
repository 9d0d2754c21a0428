// Simulation speed: one VLP-16 rotation cast into the reference ring, one
// RGB-D frame, and one simulated second of every stream.
#include <benchmark/benchmark.h>

#include "tslam/hal/sim/simulator.hpp"

using namespace tslam::hal;
using namespace tslam::hal::sim;

namespace {

SimConfig referenceRing() {
  SimConfig c;  // the defaults: 6911 m ring
  c.duration_s = 600;
  return c;
}

void BM_VlpRotationCast(benchmark::State& state) {
  const Simulator sim(referenceRing());
  std::vector<LidarFiring> firings;
  std::uint64_t start = 0;
  const auto sequences = static_cast<std::uint64_t>(0.1 / 55.296e-6);  // one rotation at 10 Hz
  for (auto _ : state) {
    firings.clear();
    for (std::uint64_t n = 0; n < sequences; ++n) sim.castFiringSequence(start + n, firings);
    start += 50 * sequences;  // a different place each time (5 s further along)
    benchmark::DoNotOptimize(firings.data());
  }
  state.counters["rays"] = static_cast<double>(sequences * 16);
}
BENCHMARK(BM_VlpRotationCast)->Unit(benchmark::kMillisecond);

void BM_RgbdFrame(benchmark::State& state) {
  const Simulator sim(referenceRing());
  double t = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.renderCamera(timeFromSeconds(t)).depth.data());
    t += 5;
  }
}
BENCHMARK(BM_RgbdFrame)->Unit(benchmark::kMillisecond);

// All streams for state.range(0) simulated seconds; camera on or off.
void BM_SimulatedSecond(benchmark::State& state) {
  SimConfig c = referenceRing();
  c.duration_s = 10;
  c.camera.enabled = state.range(0) != 0;
  std::size_t messages = 0;
  for (auto _ : state) {
    Simulator sim(c);
    while (auto m = sim.next()) ++messages;
  }
  state.counters["sim_s_per_iter"] = c.duration_s;
  state.counters["messages"] = static_cast<double>(messages) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SimulatedSecond)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_BuildReferenceRing(benchmark::State& state) {
  for (auto _ : state) {
    const World w(referenceRing());
    benchmark::DoNotOptimize(w.primitiveCount());
  }
}
BENCHMARK(BM_BuildReferenceRing)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
