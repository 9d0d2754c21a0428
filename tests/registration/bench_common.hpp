#pragma once
// What the registration benchmark's parts share: the common parameters, the
// input pair, and the timing of one method's prepare + align.
#include <benchmark/benchmark.h>

#include <ctime>
#include <map>
#include <string>
#include <utility>

#include "tslam/registration/icp.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::registration::bench {

namespace reg = tslam::registration;

inline constexpr double kVoxel = 0.25;
inline constexpr int kNeighbours = 15;
inline constexpr double kMaxDistance = 1.0;
inline constexpr int kMaxIterations = 30;

struct Pair {
  std::string name;
  reg::PointCloud source, target;  // voxelised
  Eigen::Isometry3d T_reference = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_guess = Eigen::Isometry3d::Identity();
};

// One method's figures on one pair, from its last benchmark run.
struct Figures {
  double preprocess_ms = 0, register_ms = 0;
  int iterations = 0;
  reg::PoseError error;
};
// pair -> method -> figures, filled by the benchmarks, printed at the end.
extern std::map<std::string, std::map<std::string, Figures>> g_figures;

inline reg::IcpConfig icpConfig() {
  reg::IcpConfig c;
  c.max_correspondence_distance_m = kMaxDistance;
  c.max_iterations = kMaxIterations;
  c.threads = 1;
  return c;
}

// Process CPU time: on a shared machine wall time measures the neighbours'
// load; every method runs on one thread, so CPU time is its cost.
inline double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Runs `prepare` then `align` per benchmark iteration, timing each part.
template <typename Prepare, typename Align>
void runTimed(benchmark::State& state, const Pair& pair, const std::string& method, Prepare prepare, Align align) {
  Figures f;
  double prep = 0, regi = 0;
  for (auto _ : state) {
    const double t0 = cpuMs();
    auto prepared = prepare();
    const double t1 = cpuMs();
    auto [T, iterations] = align(prepared);
    const double t2 = cpuMs();
    prep += t1 - t0;
    regi += t2 - t1;
    f.iterations = iterations;
    f.error = reg::poseError(T, pair.T_reference);
  }
  f.preprocess_ms = prep / static_cast<double>(state.iterations());
  f.register_ms = regi / static_cast<double>(state.iterations());
  state.counters["preprocess_ms"] = f.preprocess_ms;
  state.counters["register_ms"] = f.register_ms;
  state.counters["iterations"] = f.iterations;
  state.counters["t_err_m"] = f.error.translation_m;
  state.counters["r_err_deg"] = f.error.rotation_deg;
  g_figures[pair.name][method] = f;
}

#ifdef TSLAM_HAVE_PCL
void benchPcl(benchmark::State& state, const Pair& pair);
#endif
#ifdef TSLAM_HAVE_OPEN3D
void benchOpen3d(benchmark::State& state, const Pair& pair);
#endif

}  // namespace tslam::registration::bench
