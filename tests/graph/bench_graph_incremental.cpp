// What one incremental optimisation costs on a growing tunnel graph: a
// 6.9 km ring of keyframes with odometry edges, short-range loop closures to
// the 2nd and 3rd predecessors (what the neighbour search finds in a
// corridor) and a door prior every ~300 m. Each benchmark iteration appends
// one keyframe with its edges and runs the incremental LM (warm start, few
// iterations, ordering reused), as the pipeline does after each keyframe.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "tslam/graph/graph_config.hpp"
#include "tslam/graph/pose_graph.hpp"

using namespace tslam::graph;

namespace {

constexpr double kRingLength_m = 6900.0;
constexpr double kSpacing_m = 1.0;

Eigen::Isometry3d ringPose(int k) {
  const double radius = kRingLength_m / (2 * M_PI), a = k * kSpacing_m / radius;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << radius * std::cos(a), radius * std::sin(a), 0.0;
  T.linear() = Eigen::AngleAxisd(a + M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

class TunnelGraph {
 public:
  TunnelGraph() : graph_(Dimension::kSE3) {}

  void addKeyframe() {
    const int k = static_cast<int>(graph_.vertices().size());
    if (k == 0) {
      graph_.addVertex(0, ringPose(0), true);
      return;
    }
    const Eigen::Isometry3d odometry = ringPose(k - 1).inverse() * ringPose(k) * noise(0.02, 0.002);
    graph_.addVertex(k, graph_.estimate(k - 1) * odometry);
    addEdge(k - 1, k, odometry, EdgeKind::kOdometry);
    for (int back : {2, 3})
      if (k - back >= 0)
        addEdge(k - back, k, ringPose(k - back).inverse() * ringPose(k) * noise(0.01, 0.001), EdgeKind::kLoopClosure);
    if (k % 300 == 0) {
      Prior door;
      door.vertex = k, door.T_world_vertex = ringPose(k);
      door.information = Matrix6d::Identity() * 1e4;
      graph_.addPrior(door);
    }
  }

  PoseGraph& graph() { return graph_; }

 private:
  Eigen::Isometry3d noise(double sigma_t, double sigma_r) {
    std::normal_distribution<double> n(0.0, 1.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() << sigma_t * n(rng_), sigma_t * n(rng_), sigma_t * n(rng_);
    T.linear() = (Eigen::AngleAxisd(sigma_r * n(rng_), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(sigma_r * n(rng_), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix();
    return T;
  }
  void addEdge(int i, int j, const Eigen::Isometry3d& Z, EdgeKind kind) {
    Edge e;
    e.from = i, e.to = j, e.T_from_to = Z, e.kind = kind;
    e.information = Matrix6d::Identity() * 100.0;
    graph_.addEdge(e);
  }

  PoseGraph graph_;
  std::mt19937 rng_{42};
};

void BM_IncrementalOptimise(benchmark::State& state) {
  TunnelGraph tunnel;
  const GraphConfig config;
  for (int k = 0; k < state.range(0); ++k) tunnel.addKeyframe();
  tunnel.graph().optimize(config.batch);
  int iterations = 0, reused = 0;
  for (auto _ : state) {
    tunnel.addKeyframe();
    const OptimizeSummary s = tunnel.graph().optimize(config.incremental);
    iterations += s.iterations;
    reused += s.reused_ordering ? 1 : 0;
  }
  state.counters["vertices"] = static_cast<double>(tunnel.graph().vertices().size());
  state.counters["lm_iters"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["ordering_reused"] = benchmark::Counter(reused, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_IncrementalOptimise)->Arg(1000)->Arg(5000)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_BatchOptimise(benchmark::State& state) {
  const GraphConfig config;
  for (auto _ : state) {
    state.PauseTiming();
    TunnelGraph tunnel;
    for (int k = 0; k < state.range(0); ++k) tunnel.addKeyframe();
    state.ResumeTiming();
    benchmark::DoNotOptimize(tunnel.graph().optimize(config.batch));
  }
}
BENCHMARK(BM_BatchOptimise)->Arg(5000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
