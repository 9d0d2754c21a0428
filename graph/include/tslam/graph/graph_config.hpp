#pragma once
// Configuration of the graph stage (mapped to YAML section `graph` by the app).
#include <string>

#include "tslam/graph/loop_consistency.hpp"
#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct KernelConfig {
  std::string type = "none";  // none | huber | cauchy | dcs
  double width = 1.0;         // Huber/Cauchy: error norm in sigmas; DCS: Phi (chi2 units)
  RobustKernel kernel() const { return {kernelTypeFromName(type), width}; }
};

struct NeighbourConfig {
  int k = 5;                     // at most this many earlier keyframes per new keyframe
  double radius_m = 0.0;         // 0: k nearest; > 0: within this radius, at most k
  int exclude_predecessors = 3;  // the immediate predecessors are matched by odometry already
};

struct GraphConfig {
  LmOptions batch;              // the final / offline optimisation
  LmOptions incremental = [] {  // after each keyframe: warm-started, a few iterations
    LmOptions o;
    o.max_iterations = 5;
    o.function_tolerance = 1e-5;
    return o;
  }();
  KernelConfig odometry_kernel;                  // odometry edges: trusted, plain LS
  KernelConfig loop_closure_kernel{"dcs", 1.0};  // loop closures: may be false, DCS
  KernelConfig prior_kernel;                     // door / station priors
  NeighbourConfig neighbours;
  // Before each batch solve, loop closures that disagree with the others over
  // the odometry chain are switched off (loop_consistency.hpp), and DCS is
  // graduated (optimizeGraduated). Off by default: the planar profile turns
  // them on (its loops close after metres of drift); the 3D pipeline's were
  // tuned without them.
  bool check_loop_consistency = false;
  ConsistencyConfig loop_consistency;
  bool graduate_dcs = false;
  bool chordal_init = false;  // chordal initialisation before the batch solve
};

}  // namespace tslam::graph
