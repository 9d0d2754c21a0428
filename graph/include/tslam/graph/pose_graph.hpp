#pragma once
// The pose graph: SE(3) vertices (or SE(2), for planar graphs) with
// relative-pose edges, unary pose priors and fixed vertices, solved by our own
// sparse Levenberg-Marquardt (lm_solver.cpp). Everything is in g2o's error
// convention (residuals.hpp), so information matrices from g2o files mean
// what they say and chi2 is comparable with g2o and Ceres.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "tslam/geometry/lie.hpp"
#include "tslam/graph/robust_kernel.hpp"

namespace tslam::graph {

using VertexId = std::int64_t;
using geometry::Matrix6d;
using geometry::Vector6d;

// kSE2 graphs keep their poses as Isometry3d with z = 0 and a pure yaw
// rotation; their information matrices are 3x3 over (x, y, theta), stored in
// the top-left block of the 6x6 field.
enum class Dimension { kSE2, kSE3 };

// What an edge is, so configuration can pick a robust kernel per kind.
enum class EdgeKind { kOdometry, kLoopClosure, kOther };

struct Vertex {
  VertexId id = 0;
  Eigen::Isometry3d T_world_vertex = Eigen::Isometry3d::Identity();
  bool fixed = false;
};

// Relative-pose measurement T_from_to with its information matrix in g2o's
// convention: error = [translation of E; vector part of quaternion of E],
// E = T_from_to^-1 * T_world_from^-1 * T_world_to (rows x, y, z, qx, qy, qz;
// SE(2): x, y, theta).
struct Edge {
  VertexId from = 0;
  VertexId to = 0;
  Eigen::Isometry3d T_from_to = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();
  RobustKernel kernel;
  EdgeKind kind = EdgeKind::kOther;
};

// A unary measurement of one vertex's pose (a section door, the charging
// station): the edge from a fixed world origin, same convention.
struct Prior {
  VertexId vertex = 0;
  Eigen::Isometry3d T_world_vertex = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();
  RobustKernel kernel;
};

// A measurement of one vertex's roll and pitch alone: the world's up
// direction seen in the vertex frame (the IMU's gravity, unit length). Its
// error is R^T z_world - up_vertex across up_vertex (2 components, radians
// for small angles, residuals.hpp attitudeError), so no heading and no
// position enter it. SE(3) graphs only.
struct AttitudePrior {
  VertexId vertex = 0;
  Eigen::Vector3d up_vertex = Eigen::Vector3d::UnitZ();
  Eigen::Matrix2d information = Eigen::Matrix2d::Identity();
  RobustKernel kernel;
};

enum class Termination {
  kFunctionTolerance,   // relative cost decrease below function_tolerance
  kParameterTolerance,  // step norm below parameter_tolerance
  kGradientTolerance,   // gradient max-norm below gradient_tolerance
  kMaxIterations,
  kNoProgress,          // damping grew past max_lambda without an accepted step
  kLinearSolverFailed,  // factorisation failed even with damping
  kNothingToOptimise,   // no free vertex or no residual
};
std::string terminationName(Termination t);

struct LmOptions {
  int max_iterations = 100;           // accepted + rejected LM steps
  double function_tolerance = 1e-6;   // stop when |dF| / F < this after an accepted step
  double parameter_tolerance = 1e-8;  // stop when |step| < this * (|x| + this)
  double gradient_tolerance = 1e-10;  // stop when max |gradient| < this
  double initial_lambda = 1e-4;       // Marquardt damping lambda * diag(H) at the start
  double max_lambda = 1e16;           // give up (kNoProgress) beyond this damping
  double min_diagonal = 1e-6;         // clamp of diag(H) in the damping term
  // Reuse the previous fill-reducing ordering for vertices that already
  // existed and put newly appended vertices last (as iSAM does); a full AMD
  // ordering is recomputed when the graph grew by more than this fraction
  // since the last full ordering. 0 recomputes on every change.
  double reorder_growth_fraction = 0.1;
};

struct OptimizeSummary {
  double chi2_initial = 0.0;  // sum e^T Omega e (g2o convention), no kernel
  double chi2_final = 0.0;
  double cost_initial = 0.0;  // sum rho(e^T Omega e): what LM minimises
  double cost_final = 0.0;
  int iterations = 0;  // LM iterations (accepted and rejected steps)
  int accepted_steps = 0;
  double solve_ms = 0.0;  // wall time of optimize()
  Termination termination = Termination::kMaxIterations;
  bool reused_symbolic = false;       // structure unchanged: pattern and symbolic factorisation reused
  bool reused_ordering = false;       // only appended: previous ordering kept, new vertices placed last
  std::vector<VertexId> gauge_fixed;  // vertices held fixed because their component had no anchor
};

class PoseGraph {
 public:
  explicit PoseGraph(Dimension dimension = Dimension::kSE3);
  ~PoseGraph();
  PoseGraph(const PoseGraph& other);
  PoseGraph& operator=(const PoseGraph& other);
  PoseGraph(PoseGraph&&) noexcept;
  PoseGraph& operator=(PoseGraph&&) noexcept;

  Dimension dimension() const noexcept { return dimension_; }
  // Tangent-space size of one vertex: 3 (SE(2)) or 6 (SE(3)).
  int vertexDof() const noexcept { return dimension_ == Dimension::kSE2 ? 3 : 6; }

  // Throws std::invalid_argument on a duplicate id (or a non-planar pose in
  // an SE(2) graph, which is projected otherwise silently: it is rejected).
  void addVertex(VertexId id, const Eigen::Isometry3d& T_world_vertex, bool fixed = false);
  // Throws std::invalid_argument naming the unknown vertex / bad information.
  std::size_t addEdge(const Edge& edge);
  std::size_t addPrior(const Prior& prior);
  // Throws std::invalid_argument on an unknown vertex, an SE(2) graph, a
  // direction that is not unit length or a bad information matrix.
  std::size_t addAttitudePrior(const AttitudePrior& prior);

  bool hasVertex(VertexId id) const { return index_.count(id) != 0; }
  const Vertex& vertex(VertexId id) const;
  const Eigen::Isometry3d& estimate(VertexId id) const { return vertex(id).T_world_vertex; }
  void setEstimate(VertexId id, const Eigen::Isometry3d& T_world_vertex);
  void setFixed(VertexId id, bool fixed);
  // Kernel of every edge of one kind (configuration applies it per kind).
  void setKernel(EdgeKind kind, const RobustKernel& kernel);

  // In insertion order.
  const std::vector<Vertex>& vertices() const noexcept { return vertices_; }
  const std::vector<Edge>& edges() const noexcept { return edges_; }
  const std::vector<Prior>& priors() const noexcept { return priors_; }
  const std::vector<AttitudePrior>& attitudePriors() const noexcept { return attitude_priors_; }
  // Mutable access to measurements (information, kernel); the structure
  // (from/to) must not be changed through it.
  Edge& edge(std::size_t index) { return edges_.at(index); }
  std::size_t vertexIndex(VertexId id) const;

  // sum e^T Omega e over edges and priors, g2o convention, no kernel.
  double chi2() const;
  // sum rho(e^T Omega e): the robust cost.
  double robustCost() const;

  // Levenberg-Marquardt from the current estimates (warm start). A connected
  // component with no fixed vertex and no prior has its first vertex held
  // fixed for the solve (reported in the summary).
  OptimizeSummary optimize(const LmOptions& options = {});

  // Marginal covariances at the current estimate (call after optimize()),
  // in the tangent space of the solver's right perturbation
  // T <- T * (dt, Exp(dw)): order (dt, dw) for SE(3), (dx, dy, dtheta) for
  // SE(2). Covariances are relative to the fixed vertices / priors.
  // Throws std::runtime_error if the information matrix is singular.
  std::vector<Eigen::MatrixXd> marginalCovariances(const std::vector<VertexId>& ids) const;
  // Covariance of each vertex's position, in world axes (3x3; SE(2): z row
  // and column are zero).
  std::vector<Eigen::Matrix3d> positionCovariancesWorld(const std::vector<VertexId>& ids) const;

  // The solver's state kept between optimize() calls (lm_solver.cpp).
  struct SolverCache;

 private:
  void invalidateStructure();

  Dimension dimension_;
  std::vector<Vertex> vertices_;
  std::vector<Edge> edges_;
  std::vector<Prior> priors_;
  std::vector<AttitudePrior> attitude_priors_;
  std::unordered_map<VertexId, std::size_t> index_;
  std::unique_ptr<SolverCache> cache_;  // symbolic analysis reused across optimize() calls
};

}  // namespace tslam::graph
