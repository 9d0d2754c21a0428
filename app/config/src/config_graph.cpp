// The `graph` section: pose-graph solver, robust kernels, neighbour search.
#include "tslam/app/config.hpp"
#include "tslam/graph/graph_config.hpp"

namespace tslam::app {

namespace g = tslam::graph;

namespace {

void describe(ConfigVisitor& v, g::LmOptions& c) {
  v.field("max_iterations", c.max_iterations, "Levenberg-Marquardt iterations (accepted and rejected steps)",
          Range::atLeast(1));
  v.field("function_tolerance", c.function_tolerance, "stop when the relative cost decrease falls below this",
          Range::positive());
  v.field("parameter_tolerance", c.parameter_tolerance, "stop when the step is this small relative to the state",
          Range::positive());
  v.field("gradient_tolerance", c.gradient_tolerance, "stop when the largest gradient entry falls below this",
          Range::positive());
  v.field("initial_lambda", c.initial_lambda, "initial Marquardt damping (times diag of the normal matrix)",
          Range::positive());
  v.field("max_lambda", c.max_lambda, "give up when the damping grows past this", Range::positive());
  v.field("min_diagonal", c.min_diagonal, "lower clamp of the damping diagonal", Range::positive());
  v.field(
      "reorder_growth_fraction", c.reorder_growth_fraction,
      "keep the fill-reducing ordering (new vertices last) until the graph grew by this fraction; 0: always reorder",
      Range::atLeast(0));
}

void describe(ConfigVisitor& v, g::KernelConfig& c) {
  v.choice("type", c.type, {"none", "huber", "cauchy", "dcs"},
           "robust kernel: none, huber, cauchy, dcs (dynamic covariance scaling, for false loop closures)");
  v.field("width", c.width, "Huber/Cauchy: error norm in sigmas where it leaves the quadratic; DCS: Phi (chi2)",
          Range::positive());
}

void describe(ConfigVisitor& v, g::NeighbourConfig& c) {
  v.field("k", c.k, "register each keyframe against at most this many earlier keyframes", Range::atLeast(0));
  v.field("radius_m", c.radius_m, "0: the k nearest; > 0: those within this radius, at most k", Range::atLeast(0));
  v.field("exclude_predecessors", c.exclude_predecessors,
          "skip this many immediate predecessors (already linked by odometry)", Range::atLeast(0));
}

void describe(ConfigVisitor& v, g::ConsistencyConfig& c) {
  v.field("closure_sigma_m", c.closure_sigma_m, "each loop closure's own doubt in translation", Range::positive());
  v.field("closure_sigma_deg", c.closure_sigma_deg, "each loop closure's own doubt in rotation", Range::positive());
  v.field("chain_sigma_per_sqrt_m", c.chain_sigma_per_sqrt_m,
          "odometry chain's translation doubt per sqrt(metre) of path between two closures' ends", Range::positive());
  v.field("chain_sigma_deg_per_sqrt_m", c.chain_sigma_deg_per_sqrt_m,
          "odometry chain's heading doubt per sqrt(metre) of path (also grows sideways)", Range::positive());
  v.field("chain_drift_deg_per_m", c.chain_drift_deg_per_m,
          "odometry chain's systematic heading drift per metre of path (sideways: its integral)", Range::atLeast(0));
  v.field("max_span_m", c.max_span_m, "closures whose ends are farther apart along the path are not compared",
          Range::positive());
  v.field("gate_sigmas", c.gate_sigmas, "two closures disagree beyond this many sigmas", Range::positive());
}

}  // namespace

void describe(ConfigVisitor& v, g::GraphConfig& c) {
  v.section("batch", "the final (offline) optimisation", [&] { describe(v, c.batch); });
  v.section("incremental", "the optimisation after each keyframe (warm-started)", [&] { describe(v, c.incremental); });
  v.section("odometry_kernel", "robust kernel of odometry edges", [&] { describe(v, c.odometry_kernel); });
  v.section("loop_closure_kernel", "robust kernel of loop-closure edges", [&] { describe(v, c.loop_closure_kernel); });
  v.section("prior_kernel", "robust kernel of pose priors (doors, charging station)",
            [&] { describe(v, c.prior_kernel); });
  v.section("neighbours", "keyframe neighbour search (k-d tree over vertex positions)",
            [&] { describe(v, c.neighbours); });
  v.field("check_loop_consistency", c.check_loop_consistency,
          "before each batch solve, switch off loop closures that disagree with the others (pairwise consistency)");
  v.section("loop_consistency", "pairwise consistency of loop closures over the odometry chain",
            [&] { describe(v, c.loop_consistency); });
  v.field("graduate_dcs", c.graduate_dcs,
          "batch solves graduate DCS: Phi times 100, then 10, then as configured (a drifted start's true closures pull)");
  v.field("chordal_init", c.chordal_init, "chordal initialisation (Carlone et al. 2015) before the batch solve");
}

}  // namespace tslam::app
