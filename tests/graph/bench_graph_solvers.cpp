// tslam_graph_bench_solvers [DATA_DIR [--section=ceres|sesync|robust]
// [--repeat=N] [DATASET.g2o ...]]: our sparse LM against Ceres (when
// built with it) on the public pose-graph benchmarks, in the same run, from
// the same initial estimate with the same residual (g2o convention); then
// SE-Sync's objective F at our solution against the published F*; then the
// false-loop-closure robustness experiment. Named datasets restrict every
// table to them. Prints tables; not a unit test.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "tslam/graph/g2o_io.hpp"
#include "tslam/graph/initialisation.hpp"
#include "tslam/graph/sesync.hpp"

#ifdef TSLAM_HAVE_CERES
#include "ceres_peer.hpp"
#endif

namespace fs = std::filesystem;
using namespace tslam::graph;

namespace {

fs::path dataDir(int argc, char** argv) {
  if (argc > 1) return argv[1];
  if (const char* env = std::getenv("TSLAM_DATA_DIR")) return env;
  return fs::path(TSLAM_SOURCE_DIR) / "../../shared/data";
}

// F* from reference.tsv (quantity sesync_optimal_objective), by file name.
std::map<std::string, double> publishedOptima(const fs::path& data) {
  std::map<std::string, double> out;
  std::ifstream in(data / "reference.tsv");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string dataset, file, quantity, value;
    std::getline(fields, dataset, '\t'), std::getline(fields, file, '\t');
    std::getline(fields, quantity, '\t'), std::getline(fields, value, '\t');
    if (quantity == "sesync_optimal_objective") out[fs::path(file).filename().string()] = std::stod(value);
  }
  return out;
}

// Process CPU time: the machine is shared, wall time would measure the
// neighbours. Both solvers run on one thread.
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Every g2o file of the folder, by name.
std::vector<std::string> allDatasets(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".g2o") out.push_back(entry.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> only_datasets;  // from the command line; empty: all
std::string only_section;                // from the command line; empty: all
int repeats = 1;                         // solver timings: best of this many, alternating ours / Ceres

bool wanted(const std::string& name) {
  return only_datasets.empty() || std::find(only_datasets.begin(), only_datasets.end(), name) != only_datasets.end();
}

#ifdef TSLAM_HAVE_CERES
// When ours took longer: the first iteration limit at which ours reaches
// Ceres' final chi2 (within 1e-6), and its CPU time (best of `repeats`).
void reportTimeToPeerChi2(const PoseGraph& initial, double peer_chi2, double peer_ms) {
  LmOptions options;
  for (options.max_iterations = 1; options.max_iterations <= LmOptions{}.max_iterations; ++options.max_iterations) {
    PoseGraph g = initial;
    if (g.optimize(options).chi2_final > peer_chi2 * (1.0 + 1e-6)) continue;
    double best_ms = 1e300;
    for (int r = 0; r < repeats; ++r) {
      g = initial;
      const double start = cpuMs();
      g.optimize(options);
      best_ms = std::min(best_ms, cpuMs() - start);
    }
    std::printf("    ours reaches Ceres' final chi2 after %d iterations: %.1f cpu ms, ratio %.3f\n",
                options.max_iterations, best_ms, best_ms / peer_ms);
    return;
  }
}

#endif

void compareWithCeres(const fs::path& dir) {
  std::printf(
      "\n== chi2 (g2o convention) and process CPU time (best of %d, alternating): ours with its default "
      "(optimizeFromBestStart: chordal start, and the file's when it costs less than that minimum), Ceres from "
      "the file's estimate ==\n",
      repeats);
  std::printf("%-28s %6s %6s %12s | %14s %4s %-7s %11s | %14s %4s %12s | %9s %10s\n", "dataset", "V", "E",
              "chi2 init", "ours chi2", "it", "start", "ours cpu ms", "ceres chi2", "it", "ceres cpu ms", "speedup",
              "chi2 rel");
  for (const std::string& name : allDatasets(dir)) {
    if (!wanted(name) || !fs::exists(dir / name)) continue;
    const G2oFile file = readG2o(dir / name);
    PoseGraph ours;
    OptimizeSummary s;
    BestStartSummary best;
    double ours_ms = 1e300;
#ifdef TSLAM_HAVE_CERES
    PoseGraph peer;
    CeresResult c;
    double ceres_ms = 1e300;
#endif
    for (int r = 0; r < repeats; ++r) {
      ours = file.graph;
      const double start = cpuMs();
      best = optimizeFromBestStart(ours);
      s = best.summary;
      ours_ms = std::min(ours_ms, cpuMs() - start);
#ifdef TSLAM_HAVE_CERES
      peer = file.graph;
      const double ceres_start = cpuMs();
      c = solveWithCeres(peer, s.gauge_fixed);
      ceres_ms = std::min(ceres_ms, cpuMs() - ceres_start);
#endif
    }
    std::printf("%-28s %6zu %6zu %12.6g | %14.8g %4d %-7s %11.1f |", name.c_str(), ours.vertices().size(),
                ours.edges().size(), file.graph.chi2(), s.chi2_final, s.iterations, best.start.c_str(), ours_ms);
#ifdef TSLAM_HAVE_CERES
    std::printf(" %14.8g %4d %12.1f | %9.2f %10.2e\n", peer.chi2(), c.iterations, ceres_ms, ceres_ms / ours_ms,
                (s.chi2_final - peer.chi2()) / peer.chi2());
    std::printf("    stop: ours %s; Ceres: %s\n", terminationName(s.termination).c_str(), c.termination.c_str());
    if (ours_ms > ceres_ms) reportTimeToPeerChi2(file.graph, peer.chi2(), ceres_ms);
    if (file.repaired_information > 0)
      std::printf("    %zu information matrices not PSD: both solvers see the reader's nearest-PSD repair\n",
                  file.repaired_information);
#else
    std::printf(" %14s %4s %9s | %9s %10s\n", "(no Ceres)", "-", "-", "-", "-");
#endif
  }
}

void compareWithSesync(const fs::path& data) {
  const auto optima = publishedOptima(data);
  std::printf("\n== SE-Sync objective F at our solution (--sesync-weights) vs published F* ==\n");
  std::printf("%-22s %10s | %12s %10s %8s | %12s %10s %8s\n", "dataset", "F*", "F (file)", "rel", "cpu ms",
              "F (chordal)", "rel", "cpu ms");
  for (const auto& [name, F_star] : optima) {
    if (!wanted(name) || !fs::exists(data / "posegraph" / name)) continue;
    const G2oFile file = readG2o(data / "posegraph" / name);
    std::printf("%-22s %10.4g |", name.c_str(), F_star);
    for (bool chordal : {false, true}) {
      PoseGraph g = file.graph;
      applySesyncWeights(g);
      const double start = cpuMs();
      if (chordal) chordalInitialise(g);
      g.optimize();
      const double F = sesyncObjective(g, file.graph);
      std::printf(" %12.6g %10.2e %8.1f |", F, (F - F_star) / F_star, cpuMs() - start);
    }
    std::printf("\n");
  }
}

// 10% extra loop closures between random vertex pairs, measurements drawn
// far from the truth, information copied from a real loop closure.
PoseGraph withFalseLoopClosures(const PoseGraph& clean, std::mt19937& rng) {
  PoseGraph g = clean;
  const std::size_t n = g.vertices().size(), extra = g.edges().size() / 10;
  std::uniform_int_distribution<std::size_t> pick(0, n - 1), pick_edge(0, g.edges().size() - 1);
  std::normal_distribution<double> noise(0.0, 1.0);
  const bool planar = g.dimension() == Dimension::kSE2;
  for (std::size_t added = 0; added < extra;) {
    const std::size_t a = pick(rng), b = pick(rng);
    if (a == b || (a > b ? a - b : b - a) < 10) continue;
    Edge e = clean.edges()[pick_edge(rng)];
    e.from = g.vertices()[a].id, e.to = g.vertices()[b].id, e.kind = EdgeKind::kLoopClosure;
    e.T_from_to = Eigen::Isometry3d::Identity();
    e.T_from_to.translation() << noise(rng), noise(rng), planar ? 0.0 : noise(rng);
    e.T_from_to.linear() = Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.addEdge(e);
    ++added;
  }
  return g;
}

std::pair<double, double> positionDeviation(const PoseGraph& a, const PoseGraph& b) {
  double sum_sq = 0.0, worst = 0.0;
  for (const Vertex& v : a.vertices()) {
    const double d = (v.T_world_vertex.translation() - b.estimate(v.id).translation()).norm();
    sum_sq += d * d, worst = std::max(worst, d);
  }
  return {std::sqrt(sum_sq / static_cast<double>(a.vertices().size())), worst};
}

void robustness(const fs::path& dir) {
  std::printf("\n== 10%% random false loop closures: deviation from the clean solution (m) ==\n");
  std::printf("%-22s %6s | %-8s %10s %10s %8s\n", "dataset", "false", "kernel", "RMS", "max", "cpu ms");
  for (const std::string& name : {std::string("intel.g2o"), std::string("manhattan.g2o"), std::string("sphere2500.g2o"),
                                  std::string("parking-garage.g2o")}) {
    if (!wanted(name) || !fs::exists(dir / name)) continue;
    const G2oFile file = readG2o(dir / name);
    PoseGraph clean = file.graph;
    clean.setFixed(clean.vertices().front().id, true);
    clean.optimize();
    std::mt19937 rng(2024);
    PoseGraph corrupted = withFalseLoopClosures(file.graph, rng);
    corrupted.setFixed(corrupted.vertices().front().id, true);
    for (const auto& [label, kernel] :
         {std::pair{"none", RobustKernel{}}, std::pair{"dcs 1", RobustKernel{KernelType::kDcs, 1.0}},
          std::pair{"dcs 30", RobustKernel{KernelType::kDcs, 30.0}},
          std::pair{"cauchy 1", RobustKernel{KernelType::kCauchy, 1.0}}}) {
      PoseGraph g = corrupted;
      g.setKernel(EdgeKind::kLoopClosure, kernel);
      const OptimizeSummary s = g.optimize();
      const auto [rms, worst] = positionDeviation(clean, g);
      std::printf("%-22s %6zu | %-8s %10.4f %10.4f %8.1f\n", name.c_str(),
                  corrupted.edges().size() - clean.edges().size(), label, rms, worst, s.solve_ms);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const fs::path data = dataDir(argc, argv);
  for (int k = 2; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg.rfind("--section=", 0) == 0)
      only_section = arg.substr(10);
    else if (arg.rfind("--repeat=", 0) == 0)
      repeats = std::max(1, std::stoi(arg.substr(9)));
    else
      only_datasets.push_back(arg);
  }
  if (!fs::exists(data / "posegraph")) {
    std::fprintf(stderr, "no pose-graph data under %s (give DATA_DIR or set TSLAM_DATA_DIR)\n", data.c_str());
    return 1;
  }
  try {
    if (only_section.empty() || only_section == "ceres") compareWithCeres(data / "posegraph");
    if (only_section.empty() || only_section == "sesync") compareWithSesync(data);
    if (only_section.empty() || only_section == "robust") robustness(data / "posegraph");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
