// tunnelslam graph optimize: real g2o files in a temp dir, text and JSON
// output, --init / --robust / --sesync-weights, errors naming file and line,
// exit codes.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "tslam/graph/g2o_io.hpp"
#include "tslam/graph/graph_config.hpp"

using Catch::Matchers::Contains;

namespace {

constexpr int kRingVertices = 12;
constexpr double kRingRadius = 10.0;

// Pose (x, y, theta) of ring vertex k: on a circle, heading along it.
Eigen::Vector3d ringPose(int k) {
  const double a = 2.0 * M_PI * k / kRingVertices;
  return {kRingRadius * std::cos(a), kRingRadius * std::sin(a), a + M_PI / 2};
}

// Exact relative measurement from vertex i to j, as g2o's EDGE_SE2 fields.
std::string edgeLine(int i, int j) {
  const Eigen::Vector3d a = ringPose(i), b = ringPose(j);
  const Eigen::Rotation2Dd R_a(a.z());
  const Eigen::Vector2d t = R_a.inverse() * (b.head<2>() - a.head<2>());
  std::ostringstream out;
  out.precision(17);
  out << "EDGE_SE2 " << i << ' ' << j << ' ' << t.x() << ' ' << t.y() << ' '
      << std::remainder(b.z() - a.z(), 2.0 * M_PI) << " 100 0 0 100 0 400\n";
  return out.str();
}

// A consistent SE(2) ring (optimum chi2 = 0): odometry, two loop closures;
// vertex estimates perturbed unless `with_vertices` is false.
std::string ringGraph(bool with_vertices = true) {
  std::ostringstream out;
  out.precision(17);
  if (with_vertices)
    for (int k = 0; k < kRingVertices; ++k) {
      const Eigen::Vector3d p = ringPose(k);
      const double wobble = k == 0 ? 0.0 : 0.3 * std::sin(3.0 * k);
      out << "VERTEX_SE2 " << k << ' ' << p.x() + wobble << ' ' << p.y() - wobble << ' ' << p.z() + 0.1 * wobble
          << "\n";
    }
  for (int k = 0; k + 1 < kRingVertices; ++k) out << edgeLine(k, k + 1);
  out << edgeLine(kRingVertices - 1, 0) << edgeLine(0, kRingVertices / 2);
  return out.str();
}

using tslam::test::quoted;

nlohmann::json runJson(const std::string& args) {
  const auto run = tslam::test::runTunnelslam(args + " --json");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  return nlohmann::json::parse(run.out);
}

}  // namespace

TEST_CASE("graph optimize --json reports the figures and writes a graph that reads back at the optimum") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  const auto j = runJson("graph optimize " + quoted(dir / "ring.g2o") + " --init file -o " + quoted(dir / "out.g2o"));
  for (const char* key :
       {"vertices", "edges", "chi2_initial", "chi2_final", "iterations", "solve_ms", "sesync_objective", "termination"})
    CHECK(j.contains(key));
  CHECK(j.at("vertices").get<int>() == kRingVertices);
  CHECK(j.at("edges").get<int>() == kRingVertices + 1);
  CHECK(j.at("chi2_initial").get<double>() > 100.0);
  CHECK(j.at("chi2_final").get<double>() < 1e-8);
  CHECK(j.at("iterations").get<int>() >= 1);
  const auto again = runJson("graph optimize " + quoted(dir / "out.g2o") + " --init file");
  CHECK(again.at("chi2_initial").get<double>() < 1e-6);  // the written estimates are the optimum
}

TEST_CASE("graph optimize text output names the initialisation, chi2, iterations and the written file") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  const auto run =
      tslam::test::runTunnelslam("graph optimize " + quoted(dir / "ring.g2o") + " -o " + quoted(dir / "out.g2o") +
                                 " --robust cauchy --robust-edges loop-closures");
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("12 vertices, 13 edges (SE(2))"));
  CHECK_THAT(run.out, Contains("initial estimate: auto: "));
  CHECK_THAT(run.out, Contains("chi2 (g2o convention)"));
  CHECK_THAT(run.out, Contains("cauchy on loop-closures edges"));
  CHECK_THAT(run.out, Contains("iterations:"));
  CHECK_THAT(run.out, Contains("written: " + (dir / "out.g2o").string()));
  CHECK(tslam::graph::readG2o(dir / "out.g2o").graph.vertices().size() == kRingVertices);
}

TEST_CASE("graph optimize: every --init reaches the optimum, an edges-only file says it composed the estimate") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  for (const char* init : {"auto", "file", "odometry", "chordal"}) {
    INFO(init);
    const auto j = runJson("graph optimize " + quoted(dir / "ring.g2o") + " --init " + init);
    CHECK(j.at("init").get<std::string>() == init);
    CHECK(j.at("chi2_final").get<double>() < 1e-8);
  }
  tslam::test::writeFile(dir / "edges_only.g2o", "\n" + ringGraph(false) + "\n\n");
  const auto run = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "edges_only.g2o") + " --init file");
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.err, Contains("edges_only.g2o"));
  CHECK_THAT(run.err, Contains("no VERTEX line"));
  CHECK_THAT(run.out, Contains("composed from edges"));
  const auto j = runJson("graph optimize " + quoted(dir / "edges_only.g2o") + " --init file");
  CHECK(j.at("chi2_initial").get<double>() < 1e-6);  // exact odometry composed: already optimal
  CHECK(j.at("notes").size() == 1);
}

TEST_CASE("graph optimize --sesync-weights evaluates SE-Sync's objective, zero on a consistent graph") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  const auto plain = runJson("graph optimize " + quoted(dir / "ring.g2o"));
  const auto sesync = runJson("graph optimize " + quoted(dir / "ring.g2o") + " --sesync-weights");
  CHECK(sesync.at("sesync_weights").get<bool>());
  CHECK(sesync.at("sesync_objective").get<double>() < 1e-8);
  // The isotropic weights change the initial chi2 (it is evaluated with them).
  CHECK(sesync.at("chi2_initial").get<double>() != Approx(plain.at("chi2_initial").get<double>()));
}

TEST_CASE("graph optimize reports an unknown tag with its line and still optimises") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "tagged.g2o", ringGraph() + "PARAMS_SE2OFFSET 0 0 0 0\n");
  const auto run = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "tagged.g2o"));
  CHECK(run.exit_code == 0);
  CHECK_THAT(run.err, Contains("unknown tag 'PARAMS_SE2OFFSET'"));
  CHECK_THAT(run.err, Contains("(" + std::to_string(2 * kRingVertices + 2) + ")"));
}

TEST_CASE("graph optimize: bad files are errors naming the file and line (exit 1)") {
  tslam::test::TempDir dir;
  const std::string vertices = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {vertices + "EDGE_SE2 0 1 1 0 0 100 0 0 100 0\n", "bad.g2o:3: EDGE_SE2: expected 11 values, found 10"},
      {vertices + "EDGE_SE2 0 1 1 0 zero 100 0 0 100 0 400\n", "bad.g2o:3: EDGE_SE2: value 5 'zero' is not a number"},
      {vertices + "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\nFIX 7\n", "bad.g2o:4: FIX: unknown vertex 7"},
      {vertices + "VERTEX_SE3:QUAT 2 0 0 0 0 0 0 1\n", "bad.g2o:3: VERTEX_SE3:QUAT: mixes SE(2) and SE(3)"},
      {"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n", "bad.g2o:2: VERTEX_SE2: vertex 0 defined twice"},
  };
  for (const auto& [text, message] : cases) {
    INFO(text);
    tslam::test::writeFile(dir / "bad.g2o", text);
    const auto run =
        tslam::test::runTunnelslam("graph optimize " + quoted(dir / "bad.g2o") + " -o " + quoted(dir / "never.g2o"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains(message));
    CHECK(!std::filesystem::exists(dir / "never.g2o"));
  }
}

TEST_CASE("graph optimize --information: a non-PSD matrix is refused with file:line, or repaired and counted") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "bad.g2o",
                         "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 -100 0 0 100 0 400\n");
  const auto refused = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "bad.g2o") + " --information reject");
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Contains("bad.g2o:3") && Contains("--information nearest-psd or isotropic repairs it"));
  const auto j = runJson("graph optimize " + quoted(dir / "bad.g2o"));  // nearest-psd, the default
  CHECK(j.at("information").get<std::string>() == "nearest-psd");
  CHECK(j.at("repaired_information").get<int>() == 1);
  CHECK(j.at("chi2_final").get<double>() < 1e-12);
  const auto text = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "bad.g2o"));
  CHECK_THAT(text.err, Contains("first on line 3"));
  CHECK_THAT(text.out, Contains("1 not PSD, nearest-psd"));
}

TEST_CASE("graph optimize: missing, empty and unwritable files are errors (exit 1)") {
  tslam::test::TempDir dir;
  auto run = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "absent.g2o"));
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err, Contains("absent.g2o: cannot open"));
  tslam::test::writeFile(dir / "empty.g2o", "\n# nothing\n");
  run = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "empty.g2o"));
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err, Contains("empty.g2o: no edges"));
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  run = tslam::test::runTunnelslam("graph optimize " + quoted(dir / "ring.g2o") + " -o " +
                                   quoted(dir / "no_such_dir" / "out.g2o"));
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err, Contains("no_such_dir"));
}

TEST_CASE("graph: usage errors exit 2, --help exits 0") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "ring.g2o", ringGraph());
  const std::string in = quoted(dir / "ring.g2o");
  CHECK(tslam::test::runTunnelslam("graph").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize " + in + " --robust tukey").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize " + in + " --robust-edges odometry").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize " + in + " --init magic").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize " + in + " --robust-width -1").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("graph optimize " + in + " --max-iterations 0").exit_code == 2);
  const auto help = tslam::test::runTunnelslam("graph optimize --help");
  CHECK(help.exit_code == 0);
  CHECK_THAT(help.out, Contains("--sesync-weights"));
  CHECK_THAT(help.out, Contains("--robust-edges"));
}

TEST_CASE("graph optimize on a real benchmark equals the library's batch solve") {
  const auto data = tslam::test::dataDir();
  if (!data || !std::filesystem::exists(*data / "posegraph" / "intel.g2o"))
    TSLAM_SKIP("posegraph/intel.g2o not in the data dir (TSLAM_DATA_DIR)");
  const std::filesystem::path file = *data / "posegraph" / "intel.g2o";
  tslam::graph::PoseGraph g = tslam::graph::readG2o(file).graph;
  const tslam::graph::OptimizeSummary s = g.optimize(tslam::graph::GraphConfig{}.batch);
  const auto j = runJson("graph optimize " + quoted(file) + " --init file");
  CHECK(j.at("vertices").get<std::size_t>() == g.vertices().size());
  CHECK(j.at("edges").get<std::size_t>() == g.edges().size());
  CHECK(j.at("chi2_initial").get<double>() == Approx(s.chi2_initial).epsilon(1e-12));
  CHECK(j.at("chi2_final").get<double>() == Approx(s.chi2_final).epsilon(1e-9));
  CHECK(j.at("iterations").get<int>() == s.iterations);
  // --init auto (the default) keeps the lower of the two minima.
  const auto best = runJson("graph optimize " + quoted(file));
  CHECK(best.at("chi2_final").get<double>() <= s.chi2_final * (1 + 1e-9));
}
