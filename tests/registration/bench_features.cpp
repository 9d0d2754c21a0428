// Feature registration benchmark. Two studies, printed as tables:
//  1. The real KITTI pair from guesses far outside ICP's basin (yaw uniform
//     in 0..360 deg, horizontal offset uniform in 0..10 m): the source scan
//     is re-expressed in a frame moved by the offset, voxelised there, and
//     registered by ours and, in the same run, by PCL (FPFH +
//     SampleConsensusPrerejective) and Open3D (FPFH + RANSAC) when installed,
//     each then refined by our ICP. Success: the refined error within our
//     ICP's error from the identity guess (+2 cm, +0.2 deg). Time: process
//     CPU of the global stage (normals, key points/features of both clouds,
//     matching, robust fit), one thread.
//  2. The simulated ring tunnel (hal::sim), whose magnet lattice repeats
//     every 32 m: pairs of keyframe clouds (merged VLP-16-like scans) a few
//     metres apart, the source at any heading; how often the match is right,
//     off by a lattice period (aliased), at zero axial shift, otherwise
//     wrong, or declared unreliable, and how many the pipeline's gate keeps.
//   tslam_features_bench [trials] [tunnel_pairs] [scans_per_cloud] [drift_m]
//   (data: TSLAM_DATA_DIR)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bench_features_peers.hpp"
#include "tslam/hal/sim/world.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/feature_registration.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::registration::bench {

namespace {

namespace reg = tslam::registration;

constexpr double kVoxel = 0.25;
// app/pipeline/src/feature_fallback.cpp's ambiguity margin (fitness).
constexpr double kAmbiguityFitness = 0.05;

double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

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

reg::FeatureConfig ourConfig() { return {}; }

reg::IcpConfig icpConfig() {
  reg::IcpConfig c;
  c.threads = 1;
  return c;
}

#if defined(TSLAM_HAVE_PCL) || defined(TSLAM_HAVE_OPEN3D)
// The peers' settings from ours, so the comparison is like for like.
GlobalParams peerParams() {
  const reg::FeatureConfig ours = ourConfig();
  GlobalParams p;
  p.fpfh_radius_m = ours.fpfh.radius_m;
  p.inlier_distance_m = ours.ransac.inlier_distance_m;
  return p;
}
#endif

// One trial's input: the voxelised clouds (source in its moved frame) and
// the truth.
struct Trial {
  reg::PointCloud source, target;
  Eigen::Vector3f viewpoint_source = Eigen::Vector3f::Zero();
  Eigen::Isometry3d T_truth = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_identity_guess = Eigen::Isometry3d::Identity();  // the identity, in the moved frame
};

struct Outcome {
  int trials = 0, successes = 0, rejected = 0;
  std::vector<std::string> rejections;  // "trial i: why", when the method says why
  std::vector<double> global_ms;
  double refine_ms = 0.0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

reg::PreparedCloud prepare(const reg::PointCloud& voxelised, const Eigen::Vector3f& viewpoint) {
  reg::NormalConfig normals;
  normals.viewpoint = viewpoint;
  return reg::PreparedCloud::build(voxelised, normals);
}

// A global stage's answer: the pose, or none with the reason when known.
struct GlobalAnswer {
  std::optional<Eigen::Isometry3d> T_target_source;
  std::string failure;
};

// Ours as the pipeline runs it (FeatureRegistration::alignFeatures): its
// time includes its own ICP refinement (the peers' does not), which also
// settles an ambiguous coarse match; the common refinement after it starts
// at its converged pose.
GlobalAnswer ourGlobal(const Trial& t, const reg::FeatureConfig& config) {
  const auto source = prepare(t.source, t.viewpoint_source);
  const auto target = prepare(t.target, Eigen::Vector3f::Zero());
  const reg::FeatureRegistration registration(config, icpConfig());
  const auto alignment = registration.alignFeatures(source, reg::computeFeatures(source, config), target,
                                                    reg::computeFeatures(target, config));
  if (!alignment.refined.ok()) return {std::nullopt, alignment.refined.failure};
  return {alignment.refined.T_target_source, {}};
}

using GlobalMethod = std::function<GlobalAnswer(const Trial&)>;

void runMethod(const Trial& t, const GlobalMethod& method, const reg::PoseError& icp_error, Outcome& out) {
  ++out.trials;
  const double t0 = cpuMs();
  const auto [T_global, failure] = method(t);
  out.global_ms.push_back(cpuMs() - t0);
  if (!T_global) {
    ++out.rejected;
    if (!failure.empty()) out.rejections.push_back("trial " + std::to_string(out.trials - 1) + ": " + failure);
    return;
  }
  const double t1 = cpuMs();
  const auto refined =
      reg::IcpRegistration(icpConfig())
          .align(prepare(t.source, t.viewpoint_source), prepare(t.target, Eigen::Vector3f::Zero()), *T_global);
  out.refine_ms += cpuMs() - t1;
  if (!refined.ok()) return;
  const auto e = reg::poseError(refined.T_target_source, t.T_truth);
  out.successes += e.translation_m <= icp_error.translation_m + 0.02 && e.rotation_deg <= icp_error.rotation_deg + 0.2;
}

void kittiStudy(const std::filesystem::path& data, int trials) {
  const auto dir = data / "scans/kitti_pair";
  const reg::PointCloud source_raw = reg::readCloud(dir / "source.ply").cloud;
  const reg::PointCloud target = reg::voxelDownsample(reg::readCloud(dir / "target.ply").cloud, kVoxel);
  const Eigen::Isometry3d T_reference = readMatrix(dir / "T_target_source.txt");

  std::map<std::string, GlobalMethod> methods;
  methods["ours"] = [](const Trial& t) { return ourGlobal(t, ourConfig()); };
  methods["ours_mutual"] = [](const Trial& t) {
    auto c = ourConfig();
    c.mutual = true;
    return ourGlobal(t, c);
  };
  methods["ours_persist"] = [](const Trial& t) {
    auto c = ourConfig();
    c.persistence.enabled = true;
    return ourGlobal(t, c);
  };
#ifdef TSLAM_HAVE_PCL
  methods["pcl"] = [](const Trial& t) -> GlobalAnswer {
    return {pclGlobal({&t.source, &t.target, t.viewpoint_source, Eigen::Vector3f::Zero()}, peerParams()), {}};
  };
#endif
#ifdef TSLAM_HAVE_OPEN3D
  methods["open3d"] = [](const Trial& t) -> GlobalAnswer {
    return {open3dGlobal({&t.source, &t.target, t.viewpoint_source, Eigen::Vector3f::Zero()}, peerParams()), {}};
  };
#endif
  std::map<std::string, Outcome> outcomes;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int icp_alone = 0;
  for (int i = 0; i < trials; ++i) {
    const double yaw = 2 * M_PI * unit(rng), offset = 10.0 * unit(rng), heading = 2 * M_PI * unit(rng);
    // p_source = P * p_moved: the source scan expressed in a frame moved by P^-1.
    const Eigen::Isometry3d P(Eigen::Translation3d(offset * std::cos(heading), offset * std::sin(heading), 0.0) *
                              Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    Trial t;
    t.source = reg::voxelDownsample(source_raw.transformed(P.inverse()), kVoxel);
    t.target = target;
    t.viewpoint_source = (P.inverse() * Eigen::Vector3d::Zero()).cast<float>();
    t.T_truth = T_reference * P;
    t.T_identity_guess = P;
    const auto source = prepare(t.source, t.viewpoint_source);
    const auto target_prepared = prepare(t.target, Eigen::Vector3f::Zero());
    const reg::IcpRegistration icp(icpConfig());
    const auto icp_error = reg::poseError(icp.align(source, target_prepared, P).T_target_source, t.T_truth);
    const auto far = icp.align(source, target_prepared, Eigen::Isometry3d::Identity());
    icp_alone += far.ok() && reg::poseError(far.T_target_source, t.T_truth).translation_m < 0.1;
    for (const auto& [name, method] : methods) runMethod(t, method, icp_error, outcomes[name]);
  }
  std::printf("\nkitti_pair from %d far guesses (yaw 0..360 deg, offset 0..10 m; %.2f m voxel, 1 thread)\n", trials,
              kVoxel);
  std::printf("ICP alone from those guesses: %d/%d within 0.1 m\n", icp_alone, trials);
  std::printf("%-14s %9s %9s %9s %14s %14s %11s %12s %14s\n", "method", "success", "rate", "rejected", "global_cpu_ms",
              "median_ms", "refine_ms", "rate/ours", "time/ours");
  const Outcome& ours = outcomes.at("ours");
  const double ours_mean = [&] {
    double s = 0;
    for (double v : ours.global_ms) s += v;
    return s / static_cast<double>(ours.global_ms.size());
  }();
  for (const auto& [name, o] : outcomes) {
    double mean = 0;
    for (double v : o.global_ms) mean += v;
    mean /= static_cast<double>(o.global_ms.size());
    const double rate = static_cast<double>(o.successes) / o.trials;
    const double ours_rate = static_cast<double>(ours.successes) / ours.trials;
    std::printf("%-14s %5d/%-3d %8.1f%% %9d %14.1f %14.1f %11.1f %12.2f %14.2f\n", name.c_str(), o.successes, o.trials,
                100.0 * rate, o.rejected, mean, median(o.global_ms), o.refine_ms / std::max(1, o.trials - o.rejected),
                ours_rate > 0 ? rate / ours_rate : 0.0, mean / ours_mean);
  }
  for (const auto& [name, o] : outcomes)
    for (const std::string& why : o.rejections) std::printf("%s rejected %s\n", name.c_str(), why.c_str());
}

// A VLP-16-like scan (16 beams -15..15 deg, 0.4 deg azimuth, 3 cm range
// noise) from T_world_sensor, in the sensor frame.
reg::PointCloud castScan(const hal::sim::World& world, const Eigen::Isometry3d& T_world_sensor, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, 0.03);
  reg::PointCloud cloud;
  for (int beam = 0; beam < 16; ++beam) {
    const double elevation = (-15.0 + 2.0 * beam) * M_PI / 180.0;
    for (int column = 0; column < 900; ++column) {
      const double azimuth = column * 0.4 * M_PI / 180.0;
      const Eigen::Vector3d d_sensor(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                                     std::sin(elevation));
      const auto hit = world.castRay(T_world_sensor.translation(), T_world_sensor.linear() * d_sensor, 100.0);
      if (!hit || hit->range_m < 0.5) continue;
      cloud.positions.push_back((d_sensor * (hit->range_m + noise(rng))).cast<float>());
    }
  }
  return cloud;
}

// A keyframe-like cloud as the pipeline builds it: the scan at `chainage`
// merged with the `scans` - 1 scans before it, 0.15 m apart (1.5 m/s at
// 10 Hz), all in the newest scan's sensor frame, sensor at `heading`.
reg::PointCloud keyframeCloud(const hal::sim::World& world, double chainage, double heading, int scans,
                              std::mt19937_64& rng, Eigen::Isometry3d& T_world_sensor) {
  const hal::sim::SimConfig sim;
  auto sensorAt = [&](double s) {
    return world.T_world_reference(s) * Eigen::Translation3d(0.0, sim.ring.path_lateral_offset_m, 0.75) *
           Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ());
  };
  T_world_sensor = sensorAt(chainage);
  reg::PointCloud merged;
  for (int j = 0; j < scans; ++j) {
    const Eigen::Isometry3d T_world_scan = sensorAt(chainage - 0.15 * j);
    const Eigen::Isometry3f T_keyframe_scan = (T_world_sensor.inverse() * T_world_scan).cast<float>();
    for (const auto& p : castScan(world, T_world_scan, rng).positions) merged.positions.push_back(T_keyframe_scan * p);
  }
  return merged;
}

// What became of one pair, before and after the pipeline's gate.
struct TunnelTally {
  int right = 0, aliased = 0, zero_shift = 0, wrong = 0, unreliable = 0;
  int right_kept = 0, aliased_kept = 0, zero_shift_kept = 0, wrong_kept = 0;
  int ambiguous = 0;  // refused because ICP from the guess fits as well elsewhere
  // Zero-shift matches: their fitness/RMSE, and ICP's from the truth (and how far it slid).
  double zero_fitness = 0, zero_rmse = 0, truth_fitness = 0, truth_rmse = 0, truth_drift = 0;
};

// Pairs of keyframe clouds 1..10 m apart along the ring, the source at any
// heading; each feature match is classified against the truth (right: within
// 0.5 m / 2 deg; aliased: a whole number of lattice periods off along the
// axis; zero shift: at the target's own chainage) and then gated as the
// pipeline does (docs/pipeline.md, feature fallback): against a guess drawn
// around the truth with the odometry's uncertainty over `drift_m` of travel.
void tunnelStudy(int pairs, int scans, double drift_m) {
  const hal::sim::SimConfig sim;
  const hal::sim::World world(sim);
  const double period = sim.ring.half_cell_m;
  // The pipeline's defaults: degeneracy.odom_sigma_*, feature_fallback.gate_chi2.
  const double sigma_m = 0.01 + 0.02 * drift_m, sigma_rad = (0.1 + 0.2 * drift_m) * M_PI / 180.0, gate_chi2 = 16.8;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const reg::FeatureRegistration method(ourConfig(), icpConfig());
  reg::SamplingConfig sampling;
  sampling.voxel_m = kVoxel;
  TunnelTally n;
  double cpu = 0;
  for (int i = 0; i < pairs; ++i) {
    const double chainage = world.referenceLength() * unit(rng);
    const double step = 1.0 + 9.0 * unit(rng);  // the source is this far ahead along the tunnel
    Eigen::Isometry3d T_world_target, T_world_source;
    const auto target =
        reg::PreparedCloud::build(keyframeCloud(world, chainage, 0.0, scans, rng, T_world_target), sampling, {});
    const auto source = reg::PreparedCloud::build(
        keyframeCloud(world, chainage + step, 2 * M_PI * unit(rng), scans, rng, T_world_source), sampling, {});
    const Eigen::Isometry3d T_truth = T_world_target.inverse() * T_world_source;
    const double t0 = cpuMs();
    const auto alignment = method.alignFeatures(source, reg::computeFeatures(source, ourConfig()), target,
                                                reg::computeFeatures(target, ourConfig()));
    cpu += cpuMs() - t0;
    if (!alignment.refined.ok()) {
      ++n.unreliable;
      continue;
    }
    const Eigen::Isometry3d& T = alignment.refined.T_target_source;
    const auto e = reg::poseError(T, T_truth);
    const double k = (T.translation() - T_truth.translation()).x() / period;  // target x: along the tunnel
    const Eigen::Isometry3d T_guess =
        T_truth * tslam::geometry::expSE3((reg::Vector6d() << sigma_m * normal(rng), sigma_m * normal(rng), sigma_m * normal(rng),
                               sigma_rad * normal(rng), sigma_rad * normal(rng), sigma_rad * normal(rng))
                                  .finished());
    // The pipeline's ambiguity check: ICP from the guess itself fitting as
    // well somewhere else (beyond the gate's 0.1 m floor).
    const auto from_guess = reg::IcpRegistration(icpConfig()).align(source, target, T_guess);
    const bool ambiguous = from_guess.ok() && from_guess.fitness >= alignment.refined.fitness - kAmbiguityFitness &&
                           reg::poseError(from_guess.T_target_source, T).translation_m > 0.1;
    const bool kept = reg::guessDistanceSquared(T_guess, T, sigma_m, sigma_rad) <= gate_chi2 && !ambiguous;
    n.ambiguous += ambiguous;
    if (e.translation_m < 0.5 && e.rotation_deg < 2.0) {
      ++n.right, n.right_kept += kept;
    } else if (std::round(k) != 0.0 && std::abs(k - std::round(k)) * period < 2.0) {
      ++n.aliased, n.aliased_kept += kept;
    } else if (std::abs(T.translation().x()) < 0.5) {
      ++n.zero_shift, n.zero_shift_kept += kept;
      // Does the truth fit better? ICP from the truth, against the match.
      const auto from_truth = reg::IcpRegistration(icpConfig()).align(source, target, T_truth);
      n.zero_fitness += alignment.refined.fitness, n.zero_rmse += alignment.refined.rmse_m;
      n.truth_fitness += from_truth.fitness, n.truth_rmse += from_truth.rmse_m;
      n.truth_drift += reg::poseError(from_truth.T_target_source, T_truth).translation_m;
    } else {
      ++n.wrong, n.wrong_kept += kept;
      std::printf("  wrong: %.2f m / %.1f deg off (%.2f periods along the axis)\n", e.translation_m, e.rotation_deg, k);
    }
  }
  std::printf(
      "\nsimulated ring tunnel (%.0f m lattice): %d pairs of %d-scan keyframe clouds 1..10 m apart, source at any "
      "heading; %.1f ms CPU per pair\n",
      period, pairs, scans, cpu / pairs);
  std::printf("gate: guess = truth + odometry noise over %.0f m (sigma %.2f m, %.1f deg), chi2 <= %.1f\n", drift_m,
              sigma_m, sigma_rad * 180.0 / M_PI, gate_chi2);
  std::printf("%-28s %8s %8s\n", "feature match", "pairs", "kept");
  std::printf("%-28s %8d %8d\n", "right", n.right, n.right_kept);
  std::printf("%-28s %8d %8d\n", "aliased (k x period)", n.aliased, n.aliased_kept);
  std::printf("%-28s %8d %8d\n", "zero axial shift", n.zero_shift, n.zero_shift_kept);
  std::printf("%-28s %8d %8d\n", "otherwise wrong", n.wrong, n.wrong_kept);
  std::printf("%-28s %8d %8s\n", "no reliable match", n.unreliable, "-");
  std::printf("(of the reliable ones, %d refused as ambiguous: ICP from the guess fits within %.2f elsewhere)\n",
              n.ambiguous, kAmbiguityFitness);
  if (n.zero_shift > 0)
    std::printf(
        "zero-shift matches: fitness %.3f, rmse %.3f m (mean); ICP from the truth on the same pairs: fitness %.3f, "
        "rmse %.3f m, slid %.2f m from it\n",
        n.zero_fitness / n.zero_shift, n.zero_rmse / n.zero_shift, n.truth_fitness / n.zero_shift,
        n.truth_rmse / n.zero_shift, n.truth_drift / n.zero_shift);
}

}  // namespace

}  // namespace tslam::registration::bench

int main(int argc, char** argv) {
  using namespace tslam::registration::bench;
  const int trials = argc > 1 ? std::atoi(argv[1]) : 30;
  const int pairs = argc > 2 ? std::atoi(argv[2]) : 40;
  const int scans = argc > 3 ? std::atoi(argv[3]) : 8;           // scans merged per keyframe cloud (the pipeline's 8)
  const double drift_m = argc > 4 ? std::atof(argv[4]) : 100.0;  // odometry travel behind the gate's guess
  if (const auto data = dataDir(); data && trials > 0)
    kittiStudy(*data, trials);
  else
    std::printf("kitti_pair: skipped (no trials, or data not found: set TSLAM_DATA_DIR)\n");
  if (pairs > 0) tunnelStudy(pairs, std::max(1, scans), drift_m);
  return 0;
}
