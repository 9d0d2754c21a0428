// g2o text I/O: round trip, edges-only files, unknown tags, every malformed line.
#include <catch2/catch.hpp>
#include <sstream>

#include "graph_test_util.hpp"
#include "test_support.hpp"
#include "tslam/graph/g2o_io.hpp"

using namespace tslam::graph;

namespace {

G2oFile parse(const std::string& text) {
  std::istringstream in(text);
  return readG2o(in, "mem.g2o");
}

}  // namespace

TEST_CASE("g2o round trip keeps vertices, edges, information and FIX (SE3 and SE2)") {
  for (Dimension dim : {Dimension::kSE3, Dimension::kSE2}) {
    std::mt19937 rng(4);
    test::RingGraph ring = test::ringGraph(20, dim, rng, 0.1, 0.05);
    ring.graph.setFixed(3, true);
    Edge& e = ring.graph.edge(2);
    e.information(0, 1) = e.information(1, 0) = 7.5;  // an off-diagonal entry survives too
    std::stringstream text;
    writeG2o(text, ring.graph);
    const G2oFile back = readG2o(text, "roundtrip.g2o");
    CHECK(back.notes.empty());
    REQUIRE(back.graph.dimension() == dim);
    REQUIRE(back.graph.vertices().size() == ring.graph.vertices().size());
    REQUIRE(back.graph.edges().size() == ring.graph.edges().size());
    for (const Vertex& v : ring.graph.vertices()) {
      CHECK(back.graph.estimate(v.id).isApprox(v.T_world_vertex, 1e-12));
      CHECK(back.graph.vertex(v.id).fixed == v.fixed);
    }
    for (std::size_t k = 0; k < ring.graph.edges().size(); ++k) {
      const Edge &a = ring.graph.edges()[k], &b = back.graph.edges()[k];
      CHECK((a.from == b.from && a.to == b.to));
      CHECK(b.T_from_to.isApprox(a.T_from_to, 1e-12));
      const int d = ring.graph.vertexDof();
      CHECK(b.information.topLeftCorner(d, d).isApprox(a.information.topLeftCorner(d, d)));
    }
    CHECK(back.graph.chi2() == Approx(ring.graph.chi2()).epsilon(1e-9));
  }
}

TEST_CASE("an edges-only file gets estimates composed along the odometry, and says so") {
  const G2oFile f = parse(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "\n"
      "EDGE_SE2 1 2 1 0 1.5707963267948966 1 0 0 1 0 1\n"
      "EDGE_SE2 0 2 5 5 0 1 0 0 1 0 1\n"  // a (wrong) loop closure the tree must not use
      "EDGE_SE2 2 3 2 0 0 1 0 0 1 0 1\n");
  REQUIRE(f.graph.vertices().size() == 4);
  CHECK(f.composed_vertices == 4);
  REQUIRE(f.notes.size() == 1);
  CHECK_THAT(f.notes[0], Catch::Contains("spanning tree"));
  CHECK((f.graph.estimate(2).translation() - Eigen::Vector3d(2, 0, 0)).norm() < 1e-12);
  CHECK((f.graph.estimate(3).translation() - Eigen::Vector3d(2, 2, 0)).norm() < 1e-12);
  CHECK(f.graph.edges()[2].kind == EdgeKind::kLoopClosure);
}

TEST_CASE("unknown tags are reported with their lines, not silently dropped") {
  const G2oFile f = parse(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nPARAMS_SE2OFFSET 0 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "VERTEX_XY 5 1 2\nPARAMS_SE2OFFSET 1 0 0 0\n");
  REQUIRE(f.notes.size() == 2);
  CHECK_THAT(f.notes[0], Catch::Contains("PARAMS_SE2OFFSET") && Catch::Contains("2 line(s) (3, 6)"));
  CHECK_THAT(f.notes[1], Catch::Contains("VERTEX_XY") && Catch::Contains("(5)"));
}

TEST_CASE("each malformed g2o line is an error naming the source and line") {
  const std::string v0 = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
  const std::string info21 = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"VERTEX_SE2 0 1 2\n", "mem.g2o:1: VERTEX_SE2: expected 4 values, found 3"},
      {"VERTEX_SE2 0 1 2 3 4\n", "mem.g2o:1: VERTEX_SE2: expected 4 values, found 5"},
      {"VERTEX_SE2 0 1 abc 3\n", "mem.g2o:1: VERTEX_SE2: value 3 'abc' is not a number"},
      {"VERTEX_SE2 0 1 nan 3\n", "value 3 is not finite"},
      {"VERTEX_SE2 -4 1 2 3\n", "value 1 '-4' is not a vertex id"},
      {"VERTEX_SE2 1.5 1 2 3\n", "value 1 '1.5' is not a vertex id"},
      {"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 1 1\n", "mem.g2o:2: VERTEX_SE2: vertex 0 defined twice"},
      {"VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n", "mem.g2o:1: VERTEX_SE3:QUAT: quaternion is not unit"},
      {v0 + "VERTEX_SE2 1 0 0 0\n", "mem.g2o:2: VERTEX_SE2: mixes SE(2) and SE(3)"},
      {v0 + "EDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1 1 0 0\n", "mem.g2o:2: EDGE_SE3:QUAT: expected 30 values, found 12"},
      {v0 + "EDGE_SE3:QUAT 0 0 1 0 0 0 0 0 1" + info21 + "\n", "mem.g2o:2: edge 0 -> 0: connects a vertex to itself"},
      {"VERTEX_SE2 0 0 0 0\nFIX\n", "mem.g2o:2: FIX: expected at least one vertex id"},
      {"VERTEX_SE2 0 0 0 0\nFIX 9\n", "mem.g2o:2: FIX: unknown vertex 9"},
  };
  for (const auto& [text, message] : cases) {
    INFO(text);
    CHECK_THROWS_AS(parse(text), G2oError);
    CHECK_THROWS_WITH(parse(text), Catch::Contains(message));
  }
  // Not PSD is an error under the reject policy only (test_information.cpp).
  std::istringstream indefinite("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n");
  CHECK_THROWS_WITH(readG2o(indefinite, "mem.g2o", {InformationPolicy::kReject}),
                    Catch::Contains("mem.g2o:3: edge 0 -> 1: information matrix is not positive semi-definite"));
  CHECK_THROWS_WITH(readG2o(std::filesystem::path("/nonexistent/x.g2o")),
                    Catch::Contains("/nonexistent/x.g2o: cannot open"));
}

TEST_CASE("the real benchmark files load with the published sizes") {
  const auto data = tslam::test::dataDir();
  if (!data || !std::filesystem::exists(*data / "posegraph/intel.g2o")) TSLAM_SKIP("posegraph data not found");
  const G2oFile intel = readG2o(*data / "posegraph/intel.g2o");
  CHECK(intel.graph.vertices().size() == 1728);
  CHECK(intel.graph.edges().size() == 2512);
  CHECK(intel.notes.empty());
  const G2oFile kitti = readG2o(*data / "posegraph/kitti_00.g2o");  // edges only, blank lines
  CHECK(kitti.graph.vertices().size() == 4541);
  CHECK(kitti.graph.edges().size() == 4677);
  CHECK(kitti.composed_vertices == 4541);
  const G2oFile garage = readG2o(*data / "posegraph/parking-garage.g2o");
  CHECK(garage.graph.dimension() == Dimension::kSE3);
  CHECK(garage.graph.edges().size() == 6275);
}
