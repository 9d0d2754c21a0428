#include "tslam/geometry/rotation.hpp"
#include "tslam/graph/g2o_io.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "tslam/graph/initialisation.hpp"

namespace tslam::graph {

namespace {

struct Line {
  const std::string& source;
  std::size_t number;
  std::vector<std::string_view> fields;  // fields[0] is the tag

  [[noreturn]] void fail(const std::string& what) const {
    throw G2oError(source + ":" + std::to_string(number) + ": " + std::string(fields[0]) + ": " + what);
  }
  void expectCount(std::size_t count) const {
    if (fields.size() - 1 != count)
      fail("expected " + std::to_string(count) + " values, found " + std::to_string(fields.size() - 1));
  }
  double number_at(std::size_t k) const {
    double v = 0.0;
    const std::string_view f = fields[k];
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size())
      fail("value " + std::to_string(k) + " '" + std::string(f) + "' is not a number");
    if (!std::isfinite(v)) fail("value " + std::to_string(k) + " is not finite");
    return v;
  }
  VertexId id_at(std::size_t k) const {
    VertexId v = 0;
    const std::string_view f = fields[k];
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size() || v < 0)
      fail("value " + std::to_string(k) + " '" + std::string(f) + "' is not a vertex id");
    return v;
  }
};

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t k = 0;
  while (k < s.size()) {
    while (k < s.size() && std::isspace(static_cast<unsigned char>(s[k]))) ++k;
    const std::size_t start = k;
    while (k < s.size() && !std::isspace(static_cast<unsigned char>(s[k]))) ++k;
    if (k > start) out.push_back(s.substr(start, k - start));
  }
  return out;
}

Eigen::Isometry3d se2Pose(const Line& l, std::size_t first) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << l.number_at(first), l.number_at(first + 1), 0.0;
  T.linear() = Eigen::AngleAxisd(l.number_at(first + 2), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

Eigen::Isometry3d se3Pose(const Line& l, std::size_t first) {
  Eigen::Quaterniond q(l.number_at(first + 6), l.number_at(first + 3), l.number_at(first + 4), l.number_at(first + 5));
  if (std::abs(q.norm() - 1.0) > 1e-3) l.fail("quaternion is not unit (norm " + std::to_string(q.norm()) + ")");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << l.number_at(first), l.number_at(first + 1), l.number_at(first + 2);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

// Upper triangle, row by row, of a dof x dof information matrix.
Matrix6d upperTriangle(const Line& l, std::size_t first, int dof) {
  Matrix6d info = Matrix6d::Zero();
  std::size_t k = first;
  for (int r = 0; r < dof; ++r)
    for (int c = r; c < dof; ++c) info(r, c) = info(c, r) = l.number_at(k++);
  return info;
}

struct PendingEdge {
  Edge edge;
  std::size_t line;
};

class Reader {
 public:
  Reader(const std::string& source, const G2oReadOptions& options) : source_(source), options_(options) {}

  void line(std::size_t number, std::string_view text) {
    Line l{source_, number, split(text)};
    if (l.fields.empty() || l.fields[0].front() == '#') return;
    const std::string_view tag = l.fields[0];
    if (tag == "VERTEX_SE2")
      vertex(l, Dimension::kSE2);
    else if (tag == "VERTEX_SE3:QUAT")
      vertex(l, Dimension::kSE3);
    else if (tag == "EDGE_SE2")
      edge(l, Dimension::kSE2);
    else if (tag == "EDGE_SE3:QUAT")
      edge(l, Dimension::kSE3);
    else if (tag == "FIX")
      fix(l);
    else
      unknown_[std::string(tag)].push_back(number);
  }

  G2oFile finish() {
    G2oFile out{PoseGraph(dimension_.value_or(Dimension::kSE3)), {}, vertices_.size(), 0, repaired_};
    std::set<VertexId> ids;
    for (const auto& [id, T] : vertices_) ids.insert(id);
    for (const PendingEdge& p : edges_) ids.insert(p.edge.from), ids.insert(p.edge.to);
    std::vector<bool> known;
    for (VertexId id : ids) {
      const auto it = vertices_.find(id);
      out.graph.addVertex(id, it != vertices_.end() ? it->second : Eigen::Isometry3d::Identity());
      known.push_back(it != vertices_.end());
    }
    for (const PendingEdge& p : edges_) {
      try {
        out.graph.addEdge(p.edge);
      } catch (const std::invalid_argument& e) {
        throw G2oError(source_ + ":" + std::to_string(p.line) + ": " + e.what());
      }
    }
    for (const auto& [id, line] : fixed_) {
      if (!out.graph.hasVertex(id))
        throw G2oError(source_ + ":" + std::to_string(line) + ": FIX: unknown vertex " + std::to_string(id));
      out.graph.setFixed(id, true);
    }
    if (vertices_.size() < ids.size()) {
      const SpanningTreeReport r = composeSpanningTree(out.graph, known);
      out.composed_vertices = ids.size() - vertices_.size();
      out.notes.push_back(
          std::to_string(out.composed_vertices) + " of " + std::to_string(ids.size()) +
          " vertices had no VERTEX line: initial estimate composed from edges along a spanning tree" +
          (r.roots > 1 ? " (" + std::to_string(r.roots) + " disconnected components, each rooted at identity)" : ""));
    }
    if (repaired_ > 0)
      out.notes.push_back(std::to_string(repaired_) + " of " + std::to_string(edges_.size()) +
                          " edges had an information matrix that is not positive semi-definite (first on line " +
                          std::to_string(first_repaired_line_) + "): replaced by policy '" +
                          informationPolicyName(options_.information) + "'");
    for (const auto& [tag, lines] : unknown_) {
      std::string where;
      for (std::size_t k = 0; k < std::min<std::size_t>(lines.size(), 5); ++k)
        where += (k ? ", " : "") + std::to_string(lines[k]);
      out.notes.push_back("unknown tag '" + tag + "' on " + std::to_string(lines.size()) + " line(s) (" + where +
                          (lines.size() > 5 ? ", ..." : "") + "): skipped");
    }
    return out;
  }

 private:
  void setDimension(const Line& l, Dimension d) {
    if (dimension_ && *dimension_ != d) l.fail("mixes SE(2) and SE(3) elements in one graph");
    dimension_ = d;
  }

  void vertex(const Line& l, Dimension d) {
    setDimension(l, d);
    l.expectCount(d == Dimension::kSE2 ? 4 : 8);
    const VertexId id = l.id_at(1);
    if (!vertices_.emplace(id, d == Dimension::kSE2 ? se2Pose(l, 2) : se3Pose(l, 2)).second)
      l.fail("vertex " + std::to_string(id) + " defined twice");
  }

  void edge(const Line& l, Dimension d) {
    setDimension(l, d);
    const int dof = d == Dimension::kSE2 ? 3 : 6;
    l.expectCount(d == Dimension::kSE2 ? 11 : 30);
    PendingEdge p{{}, l.number};
    p.edge.from = l.id_at(1);
    p.edge.to = l.id_at(2);
    p.edge.T_from_to = d == Dimension::kSE2 ? se2Pose(l, 3) : se3Pose(l, 3);
    p.edge.information = upperTriangle(l, d == Dimension::kSE2 ? 6 : 10, dof);
    if (d == Dimension::kSE2) p.edge.information.bottomRightCorner<3, 3>().setIdentity();
    repairInformation(p);
    p.edge.kind = std::abs(p.edge.to - p.edge.from) == 1 ? EdgeKind::kOdometry : EdgeKind::kLoopClosure;
    edges_.push_back(p);
  }

  // Only the not-PSD defect is repairable: the g2o text stores one triangle,
  // so the matrix is symmetric, and the reader refused non-finite values.
  void repairInformation(PendingEdge& p) {
    const int dof = dimension_ == Dimension::kSE2 ? 3 : 6;
    if (options_.information == InformationPolicy::kReject || informationDefect(p.edge.information, dof).empty())
      return;
    p.edge.information = repairedInformation(p.edge.information, dof, options_.information);
    if (repaired_++ == 0) first_repaired_line_ = p.line;
  }

  void fix(const Line& l) {
    if (l.fields.size() < 2) l.fail("expected at least one vertex id");
    for (std::size_t k = 1; k < l.fields.size(); ++k) fixed_.emplace_back(l.id_at(k), l.number);
  }

  const std::string& source_;
  const G2oReadOptions options_;
  std::size_t repaired_ = 0, first_repaired_line_ = 0;
  std::optional<Dimension> dimension_;
  std::map<VertexId, Eigen::Isometry3d> vertices_;
  std::vector<PendingEdge> edges_;
  std::vector<std::pair<VertexId, std::size_t>> fixed_;
  std::map<std::string, std::vector<std::size_t>> unknown_;
};

void writePose(std::ostream& out, const Eigen::Isometry3d& T, Dimension d) {
  const Eigen::Vector3d& t = T.translation();
  if (d == Dimension::kSE2) {
    out << t.x() << ' ' << t.y() << ' ' << geometry::yawOf(T.linear());
    return;
  }
  const Eigen::Quaterniond q(T.linear());
  out << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w();
}

}  // namespace

G2oFile readG2o(std::istream& in, const std::string& source, const G2oReadOptions& options) {
  Reader reader(source, options);
  std::string text;
  for (std::size_t number = 1; std::getline(in, text); ++number) {
    // A last line without its line end is where a copy or a write was cut:
    // its last number may be a prefix of the one written ("0.12" of "0.125").
    if (in.eof() && text.find_first_not_of(" \t\r") != std::string::npos)
      throw G2oError(source + ":" + std::to_string(number) +
                     ": truncated: the file ends mid-line (no line end after the last record)");
    reader.line(number, text);
  }
  if (in.bad()) throw G2oError(source + ": read error");
  return reader.finish();
}

G2oFile readG2o(const std::filesystem::path& path, const G2oReadOptions& options) {
  std::ifstream in(path);
  if (!in) throw G2oError(path.string() + ": cannot open");
  return readG2o(in, path.string(), options);
}

void writeG2o(std::ostream& out, const PoseGraph& graph) {
  if (!graph.priors().empty()) throw std::invalid_argument("writeG2o: priors have no g2o representation");
  const Dimension d = graph.dimension();
  const int dof = graph.vertexDof();
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  for (const Vertex& v : graph.vertices()) {
    out << (d == Dimension::kSE2 ? "VERTEX_SE2 " : "VERTEX_SE3:QUAT ") << v.id << ' ';
    writePose(out, v.T_world_vertex, d);
    out << '\n';
  }
  for (const Edge& e : graph.edges()) {
    out << (d == Dimension::kSE2 ? "EDGE_SE2 " : "EDGE_SE3:QUAT ") << e.from << ' ' << e.to << ' ';
    writePose(out, e.T_from_to, d);
    for (int r = 0; r < dof; ++r)
      for (int c = r; c < dof; ++c) out << ' ' << e.information(r, c);
    out << '\n';
  }
  for (const Vertex& v : graph.vertices())
    if (v.fixed) out << "FIX " << v.id << '\n';
}

void writeG2o(const std::filesystem::path& path, const PoseGraph& graph) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  writeG2o(out, graph);
  out.close();  // the last buffer reaches the file here: a full disk fails here
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace tslam::graph
