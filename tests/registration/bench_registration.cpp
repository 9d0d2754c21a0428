// Registration benchmark: our point-to-plane ICP against PCL's and Open3D's
// (when installed), in the same process, on the same voxelised input, one
// thread, normals from 15 neighbours. Prints, per method, preprocessing
// (normals + k-d tree of one cloud: each keyframe is prepared once) and
// registration times, iterations and errors against the reference, then the
// time ratios. Also a synthetic straight-tunnel pair, where translation along
// the axis is unobservable.
//   tslam_registration_bench [--benchmark_* flags]   (data: TSLAM_DATA_DIR)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "bench_common.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/icp.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

namespace tslam::registration::bench {

std::map<std::string, std::map<std::string, Figures>> g_figures;

namespace {

std::optional<std::filesystem::path> dataDir() {
  const char* env = std::getenv("TSLAM_DATA_DIR");
  const std::filesystem::path dir = env ? env : std::filesystem::path(TSLAM_SOURCE_DIR) / "../shared/data";
  if (std::filesystem::exists(dir / "scans/kitti_pair/source.ply")) return dir;
  return std::nullopt;
}

Eigen::Isometry3d readMatrix(const std::filesystem::path& path) {
  std::ifstream in(path);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) in >> m(i / 4, i % 4);
  if (!in) throw std::runtime_error(path.string() + ": not a 4x4 matrix");
  return Eigen::Isometry3d(m);
}

std::optional<Pair> kittiPair() {
  const auto dir = dataDir();
  if (!dir) return std::nullopt;
  const auto scans = *dir / "scans/kitti_pair";
  Pair pair{"kitti_pair", reg::voxelDownsample(reg::readCloud(scans / "source.ply").cloud, kVoxel),
            reg::voxelDownsample(reg::readCloud(scans / "target.ply").cloud, kVoxel),
            readMatrix(scans / "T_target_source.txt"), Eigen::Isometry3d::Identity()};
  return pair;
}

// Two scans 1 m apart in a featureless 4 m x 3 m corridor, registered from
// the identity: the data cannot tell how far the robot moved along the axis;
// only the prior (the EKF increment) can.
Pair tunnelPair() {
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.05;
  scan.noise_m = 0.01;
  const Eigen::Isometry3d T_world_target(Eigen::Translation3d(0, 0, 1.2));
  const Eigen::Isometry3d T_world_source(Eigen::Translation3d(1.0, 0.1, 1.2));
  Pair pair;
  pair.name = "synthetic_tunnel";
  pair.target = reg::voxelDownsample(reg::synthetic::corridorScan(60, 4, 3, false, T_world_target, scan), kVoxel);
  scan.seed = 2;
  pair.source = reg::voxelDownsample(reg::synthetic::corridorScan(60, 4, 3, false, T_world_source, scan), kVoxel);
  pair.T_reference = T_world_target.inverse() * T_world_source;
  return pair;
}

reg::NormalConfig normalConfig() {
  reg::NormalConfig c;
  c.k_neighbours = kNeighbours;
  c.threads = 1;
  return c;
}

void benchOurs(benchmark::State& state, const Pair& pair, bool with_prior) {
  const auto source = reg::PreparedCloud::build(pair.source, normalConfig());  // prepared when it arrived
  const reg::IcpRegistration icp(icpConfig());
  std::optional<reg::MotionPrior> prior;
  if (with_prior) {
    // The EKF increment, 0.1 m / 0.1 rad standard deviation.
    prior = reg::MotionPrior{pair.T_reference, reg::Matrix6d::Identity() * 100.0};
  }
  runTimed(
      state, pair, with_prior ? "ours+prior" : "ours",
      [&] { return reg::PreparedCloud::build(pair.target, normalConfig()); },
      [&](const reg::PreparedCloud& target) {
        const auto result = icp.align(source, target, pair.T_guess, prior);
        return std::pair{result.T_target_source, result.iterations};
      });
}

void registerPair(const Pair& pair) {
  auto add = [&](const std::string& method, std::function<void(benchmark::State&)> fn) {
    benchmark::RegisterBenchmark((pair.name + "/" + method).c_str(), fn)->Unit(benchmark::kMillisecond);
  };
  add("ours", [pair](benchmark::State& s) { benchOurs(s, pair, false); });
  if (pair.name == "synthetic_tunnel") add("ours+prior", [pair](benchmark::State& s) { benchOurs(s, pair, true); });
#ifdef TSLAM_HAVE_PCL
  add("pcl", [pair](benchmark::State& s) { benchPcl(s, pair); });
#endif
#ifdef TSLAM_HAVE_OPEN3D
  add("open3d", [pair](benchmark::State& s) { benchOpen3d(s, pair); });
#endif
}

// Our ICP from the identity and from `count` guesses around the reference
// (translation up to 1 m, rotation up to 10 deg, uniform in magnitude and
// direction). Success: within 0.1 m and 1 deg of the reference.
void perturbationStudy(const Pair& pair, int count) {
  const auto source = reg::PreparedCloud::build(pair.source, normalConfig());
  const auto target = reg::PreparedCloud::build(pair.target, normalConfig());
  const reg::IcpRegistration icp(icpConfig());
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto randomAxis = [&] { return Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized(); };
  int successes = 0;
  double worst_t = 0, worst_r = 0, sum_t = 0, sum_r = 0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Isometry3d guess = pair.T_reference * Eigen::Translation3d(randomAxis() * unit(rng)) *
                                    Eigen::AngleAxisd(unit(rng) * 10.0 * M_PI / 180.0, randomAxis());
    const auto e = reg::poseError(icp.align(source, target, guess).T_target_source, pair.T_reference);
    const bool ok = e.translation_m < 0.1 && e.rotation_deg < 1.0;
    successes += ok;
    if (ok) sum_t += e.translation_m, sum_r += e.rotation_deg;
    worst_t = std::max(worst_t, e.translation_m), worst_r = std::max(worst_r, e.rotation_deg);
  }
  const auto e0 =
      reg::poseError(icp.align(source, target, Eigen::Isometry3d::Identity()).T_target_source, pair.T_reference);
  std::printf(
      "\n%s, our ICP: from identity t_err %.5f m, r_err %.4f deg; from %d perturbed guesses (<= 1 m, <= 10 deg): "
      "%d succeeded (%.1f%%, within 0.1 m / 1 deg), mean error of successes %.5f m / %.4f deg, worst %.4f m / %.3f "
      "deg\n",
      pair.name.c_str(), e0.translation_m, e0.rotation_deg, count, successes, 100.0 * successes / count,
      successes ? sum_t / successes : 0.0, successes ? sum_r / successes : 0.0, worst_t, worst_r);
}

void printTable() {
  for (const auto& [pair, methods] : g_figures) {
    std::printf("\n%s (1 thread, %.2f m voxel, normals from %d neighbours)\n", pair.c_str(), kVoxel, kNeighbours);
    std::printf("%-12s %14s %13s %10s %9s %10s %10s %12s\n", "method", "prep_cpu_ms", "reg_cpu_ms", "total_ms", "iters",
                "t_err_m", "r_err_deg", "total/ours");
    const double ours = methods.count("ours") ? methods.at("ours").preprocess_ms + methods.at("ours").register_ms : 0;
    for (const auto& [method, f] : methods) {
      const double total = f.preprocess_ms + f.register_ms;
      std::printf("%-12s %14.2f %13.2f %10.2f %9d %10.5f %10.4f %12.2f\n", method.c_str(), f.preprocess_ms,
                  f.register_ms, total, f.iterations, f.error.translation_m, f.error.rotation_deg,
                  ours > 0 ? total / ours : 0.0);
    }
  }
}

}  // namespace

}  // namespace tslam::registration::bench

int main(int argc, char** argv) {
  using namespace tslam::registration::bench;
  benchmark::Initialize(&argc, argv);
  if (const auto kitti = kittiPair()) {
    std::printf("kitti_pair: %zu / %zu points after the %.2f m voxel\n", kitti->source.size(), kitti->target.size(),
                kVoxel);
    registerPair(*kitti);
  } else {
    std::printf("kitti_pair: skipped, data not found (set TSLAM_DATA_DIR)\n");
  }
  const Pair tunnel = tunnelPair();
  std::printf("synthetic_tunnel: %zu / %zu points\n", tunnel.source.size(), tunnel.target.size());
  registerPair(tunnel);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  printTable();
  if (const auto kitti = kittiPair()) perturbationStudy(*kitti, 300);
  return 0;
}
