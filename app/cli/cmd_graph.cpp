// tunnelslam graph optimize: read a g2o pose graph, optimise it with our
// sparse Levenberg-Marquardt, write the result and print the figures.
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tslam/graph/g2o_io.hpp"
#include "tslam/graph/graph_config.hpp"
#include "tslam/graph/initialisation.hpp"
#include "tslam/graph/sesync.hpp"

namespace tslam::app::cli {

namespace {

struct OptimizeArgs {
  std::string input, output;
  std::string robust = "none";
  double robust_width = 1.0;
  std::string robust_edges = "all";
  std::string init = "auto";
  std::string information = "nearest-psd";
  bool sesync_weights = false;
  bool json = false;
  int max_iterations = graph::LmOptions{}.max_iterations;
};

// Applies --init; returns what was done, for the report.
std::string initialise(graph::G2oFile& file, const std::string& init) {
  graph::PoseGraph& g = file.graph;
  if (init == "chordal") {
    graph::chordalInitialise(g);
    return "chordal relaxation";
  }
  if (init == "odometry") {
    std::vector<bool> known(g.vertices().size(), false);
    bool any_fixed = false;
    for (std::size_t v = 0; v < known.size(); ++v) any_fixed = any_fixed || (known[v] = g.vertices()[v].fixed);
    if (!any_fixed && !known.empty()) known[0] = true;
    graph::composeSpanningTree(g, known);
    return "odometry composed along a spanning tree";
  }
  return file.composed_vertices > 0 ? "file (vertices without VERTEX lines composed from edges)" : "file";
}

// --init auto: both starts, the lower minimum; otherwise one start, one solve.
graph::OptimizeSummary initialiseAndSolve(graph::G2oFile& file, const OptimizeArgs& a, std::string& init_done,
                                          double& init_ms) {
  graph::LmOptions options = graph::GraphConfig{}.batch;
  options.max_iterations = a.max_iterations;
  graph::PoseGraph& g = file.graph;
  if (a.init == "auto") {
    const graph::BestStartSummary best = graph::optimizeFromBestStart(g, options);
    std::ostringstream what;
    what << "auto: " << (best.start == "chordal" ? "chordal relaxation" : "the file's estimate")
         << " kept (minimum from the chordal start " << best.chordal_cost << "; the file's estimate costs "
         << best.given_initial_cost
         << (best.solves == 2 ? ", solved from too)" : ", more than that minimum: not solved from)");
    init_done = what.str();
    init_ms = best.chordal_ms;
    return best.summary;
  }
  const auto start = std::chrono::steady_clock::now();
  init_done = initialise(file, a.init);
  init_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return g.optimize(options);
}

void runOptimize(const OptimizeArgs& a) {
  graph::G2oFile file;
  try {
    file = graph::readG2o(std::filesystem::path(a.input), {graph::informationPolicyFromName(a.information)});
  } catch (const graph::G2oError& e) {
    const std::string what = e.what();
    const bool not_psd = what.find("not positive semi-definite") != std::string::npos;
    throw CommandFailure(what + (not_psd ? " (--information nearest-psd or isotropic repairs it)" : ""));
  }
  for (const std::string& note : file.notes) std::cerr << "tunnelslam graph: " << a.input << ": " << note << "\n";
  graph::PoseGraph& g = file.graph;
  if (g.edges().empty()) throw CommandFailure(a.input + ": no edges: nothing to optimise");
  const graph::PoseGraph original_weights = g;
  if (a.sesync_weights) graph::applySesyncWeights(g);
  const graph::RobustKernel kernel{graph::kernelTypeFromName(a.robust), a.robust_width};
  for (std::size_t k = 0; k < g.edges().size(); ++k)
    if (a.robust_edges == "all" || g.edges()[k].kind == graph::EdgeKind::kLoopClosure) g.edge(k).kernel = kernel;

  std::string init_done;
  double init_ms = 0.0;
  const graph::OptimizeSummary s = initialiseAndSolve(file, a, init_done, init_ms);
  const double F = graph::sesyncObjective(g, original_weights);
  // An overflowing or NaN solution is no solution: say so and write nothing.
  // F alone can be undefined (an edge without translation or rotation
  // information, e.g. a repaired matrix): the solution still stands.
  if (!std::isfinite(s.chi2_initial) || !std::isfinite(s.chi2_final))
    throw CommandFailure(a.input + ": the optimisation is not finite (chi2 " + std::to_string(s.chi2_initial) + " -> " +
                         std::to_string(s.chi2_final) +
                         "): information matrices or measurements too large for double precision?" +
                         (a.output.empty() ? "" : " " + a.output + " not written"));
  if (!a.output.empty()) {
    try {
      graph::writeG2o(std::filesystem::path(a.output), g);
    } catch (const std::exception& e) {
      throw CommandFailure(e.what());
    }
  }

  if (a.json) {
    nlohmann::json j = {{"input", a.input},
                        {"vertices", g.vertices().size()},
                        {"edges", g.edges().size()},
                        {"dimension", g.dimension() == graph::Dimension::kSE2 ? "SE2" : "SE3"},
                        {"init", a.init},
                        {"init_done", init_done},
                        {"information", a.information},
                        {"repaired_information", file.repaired_information},
                        {"init_ms", init_ms},
                        {"robust", a.robust},
                        {"robust_edges", a.robust_edges},
                        {"sesync_weights", a.sesync_weights},
                        {"chi2_initial", s.chi2_initial},
                        {"chi2_final", s.chi2_final},
                        {"cost_initial", s.cost_initial},
                        {"cost_final", s.cost_final},
                        {"iterations", s.iterations},
                        {"accepted_steps", s.accepted_steps},
                        {"solve_ms", s.solve_ms},
                        {"termination", graph::terminationName(s.termination)},
                        {"sesync_objective", std::isfinite(F) ? nlohmann::json(F) : nlohmann::json(nullptr)},
                        {"notes", file.notes}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << a.input << ": " << g.vertices().size() << " vertices, " << g.edges().size() << " edges ("
            << (g.dimension() == graph::Dimension::kSE2 ? "SE(2)" : "SE(3)") << ")\n"
            << "  initial estimate: " << init_done << " (" << init_ms << " ms)\n"
            << "  weights: " << (a.sesync_weights ? "SE-Sync isotropic" : "file information matrices")
            << (file.repaired_information > 0 ? " (" + std::to_string(file.repaired_information) + " not PSD, " +
                                                    a.information + ")"
                                              : "")
            << ", robust kernel: " << a.robust << (a.robust == "none" ? "" : " on " + a.robust_edges + " edges") << "\n"
            << "  chi2 (g2o convention): " << s.chi2_initial << " -> " << s.chi2_final << "\n";
  if (a.robust != "none") std::cout << "  robust cost: " << s.cost_initial << " -> " << s.cost_final << "\n";
  std::cout << "  iterations: " << s.iterations << " (" << s.accepted_steps << " accepted), "
            << graph::terminationName(s.termination) << ", " << s.solve_ms << " ms\n"
            << "  SE-Sync objective F at the solution: "
            << (std::isfinite(F) ? std::to_string(F) : "undefined (an edge without translation or rotation information)")
            << "\n";
  if (!a.output.empty()) std::cout << "  written: " << a.output << "\n";
}

}  // namespace

void addGraphCommand(CLI::App& app) {
  auto* graph_cmd = app.add_subcommand("graph", "pose-graph tools (g2o files)");
  graph_cmd->require_subcommand(1);
  auto* cmd = graph_cmd->add_subcommand("optimize", "optimise a g2o pose graph with our sparse Levenberg-Marquardt");
  auto args = std::make_shared<OptimizeArgs>();
  cmd->add_option("input", args->input, "g2o file (VERTEX_SE2/SE3:QUAT, EDGE_SE2/SE3:QUAT, FIX)")->required();
  cmd->add_option("-o,--output", args->output, "write the optimised graph here (g2o)")
      ->check(kOutputPath)->type_name("OUT.g2o");
  cmd->add_option("--robust", args->robust, "robust kernel (see --robust-edges)")
      ->check(CLI::IsMember({"none", "huber", "cauchy", "dcs"}))
      ->capture_default_str();
  cmd->add_option("--robust-edges", args->robust_edges,
                  "edges the kernel applies to: all, or loop-closures (edges between non-consecutive ids)")
      ->check(CLI::IsMember({"all", "loop-closures"}))
      ->capture_default_str();
  cmd->add_option("--robust-width", args->robust_width, "kernel width: Huber/Cauchy in sigmas, DCS Phi in chi2")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--init", args->init,
                  "initial estimate: auto (solve from the chordal relaxation, and from the file's vertices too when "
                  "they cost less than that minimum; keep the lower), the file's vertices, odometry composed along "
                  "a spanning tree, or chordal relaxation")
      ->check(CLI::IsMember({"auto", "file", "odometry", "chordal"}))
      ->capture_default_str();
  cmd->add_option("--information", args->information,
                  "edges whose information matrix is not positive semi-definite: reject the file, project to the "
                  "nearest PSD matrix, or make each block isotropic; repairs are counted and reported")
      ->check(CLI::IsMember({"reject", "nearest-psd", "isotropic"}))
      ->capture_default_str();
  cmd->add_flag("--sesync-weights", args->sesync_weights,
                "replace every edge's information by SE-Sync's isotropic weights (compare F with published F*)");
  cmd->add_option("--max-iterations", args->max_iterations, "LM iteration limit")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "print one JSON object instead of text");
  cmd->callback([args] { runOptimize(*args); });
}

}  // namespace tslam::app::cli
