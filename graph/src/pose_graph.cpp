// Storage of the pose graph; the solver is in lm_solver.cpp.
#include "tslam/graph/pose_graph.hpp"

#include <cmath>
#include <stdexcept>

#include "solver_cache.hpp"
#include "tslam/graph/information.hpp"
#include "tslam/graph/residuals.hpp"

namespace tslam::graph {

namespace {

bool isPlanar(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  return std::abs(T.translation().z()) < 1e-9 && std::abs(R(2, 2) - 1.0) < 1e-9;
}

void checkInformation(const Matrix6d& information, int dof, const std::string& what) {
  if (const std::string defect = informationDefect(information, dof); !defect.empty())
    throw std::invalid_argument(what + ": information matrix " + defect);
}

}  // namespace

std::string terminationName(Termination t) {
  switch (t) {
    case Termination::kFunctionTolerance: return "function_tolerance";
    case Termination::kParameterTolerance: return "parameter_tolerance";
    case Termination::kGradientTolerance: return "gradient_tolerance";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kNoProgress: return "no_progress";
    case Termination::kLinearSolverFailed: return "linear_solver_failed";
    case Termination::kNothingToOptimise: return "nothing_to_optimise";
  }
  return "unknown";
}

PoseGraph::PoseGraph(Dimension dimension) : dimension_(dimension) {}
PoseGraph::~PoseGraph() = default;
PoseGraph::PoseGraph(const PoseGraph& other)
    : dimension_(other.dimension_),
      vertices_(other.vertices_),
      edges_(other.edges_),
      priors_(other.priors_),
      attitude_priors_(other.attitude_priors_),
      index_(other.index_) {}
PoseGraph& PoseGraph::operator=(const PoseGraph& other) {
  if (this != &other) *this = PoseGraph(other);
  return *this;
}
PoseGraph::PoseGraph(PoseGraph&&) noexcept = default;
PoseGraph& PoseGraph::operator=(PoseGraph&&) noexcept = default;

void PoseGraph::addVertex(VertexId id, const Eigen::Isometry3d& T_world_vertex, bool fixed) {
  if (hasVertex(id)) throw std::invalid_argument("vertex " + std::to_string(id) + " already exists");
  if (!T_world_vertex.matrix().allFinite())
    throw std::invalid_argument("vertex " + std::to_string(id) + ": non-finite pose");
  if (dimension_ == Dimension::kSE2 && !isPlanar(T_world_vertex))
    throw std::invalid_argument("vertex " + std::to_string(id) + ": pose is not planar in an SE(2) graph");
  index_.emplace(id, vertices_.size());
  vertices_.push_back({id, T_world_vertex, fixed});
}

std::size_t PoseGraph::addEdge(const Edge& edge) {
  const std::string what = "edge " + std::to_string(edge.from) + " -> " + std::to_string(edge.to);
  if (!hasVertex(edge.from) || !hasVertex(edge.to))
    throw std::invalid_argument(what + ": unknown vertex " +
                                std::to_string(hasVertex(edge.from) ? edge.to : edge.from));
  if (edge.from == edge.to) throw std::invalid_argument(what + ": connects a vertex to itself");
  if (!edge.T_from_to.matrix().allFinite()) throw std::invalid_argument(what + ": non-finite measurement");
  if (dimension_ == Dimension::kSE2 && !isPlanar(edge.T_from_to))
    throw std::invalid_argument(what + ": measurement is not planar in an SE(2) graph");
  checkInformation(edge.information, vertexDof(), what);
  edges_.push_back(edge);
  return edges_.size() - 1;
}

std::size_t PoseGraph::addPrior(const Prior& prior) {
  const std::string what = "prior on vertex " + std::to_string(prior.vertex);
  if (!hasVertex(prior.vertex)) throw std::invalid_argument(what + ": unknown vertex");
  if (!prior.T_world_vertex.matrix().allFinite()) throw std::invalid_argument(what + ": non-finite pose");
  if (dimension_ == Dimension::kSE2 && !isPlanar(prior.T_world_vertex))
    throw std::invalid_argument(what + ": pose is not planar in an SE(2) graph");
  checkInformation(prior.information, vertexDof(), what);
  priors_.push_back(prior);
  return priors_.size() - 1;
}

std::size_t PoseGraph::addAttitudePrior(const AttitudePrior& prior) {
  const std::string what = "attitude prior on vertex " + std::to_string(prior.vertex);
  if (!hasVertex(prior.vertex)) throw std::invalid_argument(what + ": unknown vertex");
  if (dimension_ == Dimension::kSE2) throw std::invalid_argument(what + ": an SE(2) graph has no roll or pitch");
  if (!prior.up_vertex.allFinite() || std::abs(prior.up_vertex.norm() - 1.0) > 1e-6)
    throw std::invalid_argument(what + ": the up direction is not a unit vector");
  Matrix6d information = Matrix6d::Zero();
  information.topLeftCorner<2, 2>() = prior.information;
  checkInformation(information, 2, what);
  attitude_priors_.push_back(prior);
  return attitude_priors_.size() - 1;
}

std::size_t PoseGraph::vertexIndex(VertexId id) const {
  const auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("no vertex " + std::to_string(id));
  return it->second;
}

const Vertex& PoseGraph::vertex(VertexId id) const { return vertices_[vertexIndex(id)]; }

void PoseGraph::setEstimate(VertexId id, const Eigen::Isometry3d& T_world_vertex) {
  if (dimension_ == Dimension::kSE2 && !isPlanar(T_world_vertex))
    throw std::invalid_argument("vertex " + std::to_string(id) + ": pose is not planar in an SE(2) graph");
  vertices_[vertexIndex(id)].T_world_vertex = T_world_vertex;
}

void PoseGraph::setFixed(VertexId id, bool fixed) {
  Vertex& v = vertices_[vertexIndex(id)];
  if (v.fixed != fixed) invalidateStructure();
  v.fixed = fixed;
}

void PoseGraph::setKernel(EdgeKind kind, const RobustKernel& kernel) {
  for (Edge& e : edges_)
    if (e.kind == kind) e.kernel = kernel;
}

void PoseGraph::invalidateStructure() { cache_.reset(); }

namespace {

template <typename Fn>
double sumOverMeasurements(const PoseGraph& g, Fn&& per_measurement) {
  double total = 0.0;
  const bool planar = g.dimension() == Dimension::kSE2;
  auto chi2 = [&](const Eigen::Isometry3d& Ti, const Eigen::Isometry3d& Tj, const Eigen::Isometry3d& Z,
                  const Matrix6d& info) {
    if (planar) {
      const Eigen::Vector3d e = se2Error(toSe2(Ti), toSe2(Tj), toSe2(Z));
      return e.dot(info.topLeftCorner<3, 3>() * e);
    }
    const Vector6d e = se3Error(toSe3(Ti), toSe3(Tj), toSe3(Z));
    return e.dot(info * e);
  };
  for (const Edge& e : g.edges())
    total += per_measurement(e.kernel, chi2(g.estimate(e.from), g.estimate(e.to), e.T_from_to, e.information));
  for (const Prior& p : g.priors())
    total += per_measurement(
        p.kernel, chi2(Eigen::Isometry3d::Identity(), g.estimate(p.vertex), p.T_world_vertex, p.information));
  for (const AttitudePrior& a : g.attitudePriors()) {
    const Eigen::Vector2d e = attitudeError(toSe3(g.estimate(a.vertex)), a.up_vertex);
    total += per_measurement(a.kernel, e.dot(a.information * e));
  }
  return total;
}

}  // namespace

double PoseGraph::chi2() const {
  return sumOverMeasurements(*this, [](const RobustKernel&, double s) { return s; });
}

double PoseGraph::robustCost() const {
  return sumOverMeasurements(*this, [](const RobustKernel& k, double s) { return k.rho(s); });
}

}  // namespace tslam::graph
