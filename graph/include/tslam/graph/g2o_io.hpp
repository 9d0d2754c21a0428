#pragma once
// g2o text format: VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT, EDGE_SE3:QUAT, FIX.
#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "tslam/graph/information.hpp"
#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

// A malformed file: the message names the source and line.
class G2oError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct G2oFile {
  PoseGraph graph;
  // Things the reader did that the caller should show the user: unknown tags
  // (skipped, with their lines) and estimates composed along a spanning tree
  // for vertices that had no VERTEX line.
  std::vector<std::string> notes;
  std::size_t vertex_lines = 0;       // vertices that came with an estimate
  std::size_t composed_vertices = 0;  // vertices initialised from edges
  std::size_t repaired_information = 0;  // edges whose non-PSD information the policy replaced
};

struct G2oReadOptions {
  // What to do with an edge whose information matrix is not positive
  // semi-definite (information.hpp); a repair is counted and noted.
  InformationPolicy information = InformationPolicy::kNearestPsd;
};

// `source` names the input in messages. Throws G2oError.
G2oFile readG2o(std::istream& in, const std::string& source, const G2oReadOptions& options = {});
G2oFile readG2o(const std::filesystem::path& path, const G2oReadOptions& options = {});

// Writes vertices (insertion order), edges, priors are not representable in
// g2o's core format and are rejected (std::invalid_argument), FIX lines.
void writeG2o(std::ostream& out, const PoseGraph& graph);
void writeG2o(const std::filesystem::path& path, const PoseGraph& graph);

}  // namespace tslam::graph
