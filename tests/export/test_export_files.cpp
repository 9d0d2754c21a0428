#include <algorithm>
#include <catch2/catch.hpp>
#include <cstring>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "export_test_util.hpp"
#include "test_support.hpp"
#include "tslam/app/export/export_run.hpp"
#include "tslam/registration/cloud_io.hpp"

using namespace tslam::app::exports;
using namespace tslam::test::exporting;
using Catch::Contains;
namespace fs = std::filesystem;

namespace {

struct PlyHeader {
  std::string format;
  std::size_t vertices = 0;
  std::vector<std::string> properties;  // "type name"
  std::size_t header_bytes = 0;
};

PlyHeader readPlyHeader(const std::string& bytes) {
  PlyHeader h;
  const std::size_t end = bytes.find("end_header\n");
  REQUIRE(end != std::string::npos);
  h.header_bytes = end + std::strlen("end_header\n");
  std::istringstream in(bytes.substr(0, end));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("format ", 0) == 0) h.format = line.substr(7);
    if (line.rfind("element vertex ", 0) == 0) h.vertices = std::stoul(line.substr(15));
    if (line.rfind("property ", 0) == 0) h.properties.push_back(line.substr(9));
  }
  return h;
}

// One synthetic run exported once for all the read-back checks.
struct ExportedRun {
  tslam::test::TempDir dir;
  SyntheticRun run;
  ExportResult result;
  ExportedRun() : run(writeSyntheticRun(dir.path())), result(exportRun(dir.path())) {}
};

ExportedRun& exported() {
  static ExportedRun instance;
  return instance;
}

}  // namespace

TEST_CASE("export: radiation.csv has one row per reading with the documented columns") {
  const auto& e = exported();
  const Csv csv = readCsv(e.dir / "radiation.csv");
  CHECK(csv.header == std::vector<std::string>{"t", "x", "y", "z", "chainage_m", "dose_rate_uSv_h", "counts",
                                               "interval_s", "sigma_m", "sigma_chainage_m", "ekf_x", "ekf_y", "ekf_z",
                                               "ekf_chainage_m"});
  REQUIRE(csv.rows.size() == static_cast<std::size_t>(e.run.readings));
  CHECK(e.result.readings == csv.rows.size());
  // Reading 10 (t = 10 s) counted from 9 to 10 s: placed at 9.5 s, x = (9.5 - 0.1) * 1.5.
  CHECK(std::stod(csv.at(9, "t")) == Approx(10.0));
  CHECK(std::stod(csv.at(9, "x")) == Approx(14.1));
  CHECK(std::stod(csv.at(9, "chainage_m")) == Approx(14.1));
  CHECK(std::stod(csv.at(9, "ekf_x")) == Approx(14.1 * 1.02));
  CHECK(std::stod(csv.at(9, "sigma_chainage_m")) == Approx(std::sqrt(0.01 + 0.001 * 14.1)));
}

TEST_CASE("export: monitors.csv gives every monitor a status, the dead one flagged") {
  const auto& e = exported();
  const Csv csv = readCsv(e.dir / "monitors.csv");
  REQUIRE(csv.rows.size() == 3);
  CHECK(csv.header.at(0) == "id");
  CHECK(csv.header.at(1) == "status");
  const std::set<std::string> statuses{"agrees", "suspect", "disagrees", "not_surveyed"};
  for (std::size_t i = 0; i < csv.rows.size(); ++i) CHECK(statuses.count(csv.at(i, "status")) == 1);
  CHECK(csv.at(0, "status") == "agrees");
  // Dead in a weak field 1.5 m from the lane, at the end of the run: flagged (|z| > 3).
  CHECK((csv.at(1, "status") == "disagrees" || csv.at(1, "status") == "suspect"));
  CHECK(std::stod(csv.at(1, "z")) < -3.0);
  CHECK(csv.at(2, "status") == "not_surveyed");
  REQUIRE(e.result.score);
  CHECK(e.result.score->faulty_flagged == 1);
  CHECK(e.result.score->faulty_surveyed == 1);
  CHECK(e.result.score->healthy_flagged == 0);
  CHECK(e.result.score->healthy_not_surveyed == 1);
}

TEST_CASE("export: map.ply is binary little-endian with standard properties, poses in red") {
  const auto& e = exported();
  const std::string bytes = tslam::test::readFile(e.dir / "map.ply");
  const PlyHeader h = readPlyHeader(bytes);
  CHECK(h.format == "binary_little_endian 1.0");
  CHECK(h.properties == std::vector<std::string>{"float x", "float y", "float z", "uchar red", "uchar green",
                                                 "uchar blue", "float intensity"});
  constexpr std::size_t kVertexBytes = 3 * 4 + 3 + 4;
  REQUIRE(bytes.size() == h.header_bytes + h.vertices * kVertexBytes);
  std::size_t red = 0;
  for (std::size_t i = 0; i < h.vertices; ++i) {
    const char* v = bytes.data() + h.header_bytes + i * kVertexBytes;
    red += static_cast<unsigned char>(v[12]) == 255 && v[13] == 0 && v[14] == 0;
  }
  CHECK(red == static_cast<std::size_t>(e.run.keyframes) * 27);  // a 27-point marker per pose
  // The project's own reader (as other tools would) reads it back: walls at y = +-2 m.
  const auto cloud = tslam::registration::readCloud(e.dir / "map.ply");
  CHECK(cloud.cloud.size() == h.vertices);
  std::size_t on_walls = 0;
  for (const auto& p : cloud.cloud.positions) on_walls += std::abs(std::abs(p.y()) - 2.0f) < 0.01f;
  CHECK(on_walls == h.vertices - red);
}

TEST_CASE("export: plots are written as PNG and well-formed SVG") {
  const auto& e = exported();
  for (const char* stem :
       {"tunnel", "dose_vs_chainage", "top_view", "error_vs_distance", "trajectories", "error_since_door"}) {
    INFO(stem);
    const cv::Mat png = cv::imread((e.dir / (std::string(stem) + ".png")).string());
    REQUIRE_FALSE(png.empty());
    CHECK(png.cols >= 400);
    const std::string svg = tslam::test::readFile(e.dir / (std::string(stem) + ".svg"));
    CHECK(svg.rfind("<?xml", 0) == 0);
    CHECK_THAT(svg, Contains("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    std::string problem;
    CHECK(wellFormedXml(svg, problem));
    INFO(problem);
  }
  const std::string dose = tslam::test::readFile(e.dir / "dose_vs_chainage.svg");
  CHECK_THAT(dose, Contains(">mon-002<") && Contains(">door-01<") && Contains("<polyline"));
  // The straightened tunnel labels the flagged monitor, and the units are written µSv/h.
  const std::string tunnel = tslam::test::readFile(e.dir / "tunnel.svg");
  CHECK_THAT(tunnel, Contains(">mon-002<") && Contains("\xC2\xB5Sv/h") && Contains(">door-01<"));
  CHECK(tunnel.find(">mon-001<") == std::string::npos);  // agrees: not labelled
  const std::string top = tslam::test::readFile(e.dir / "top_view.svg");
  CHECK_THAT(top, Contains("x [m]") && Contains(" m</text>"));  // axes and the scale bar
}

TEST_CASE("export: verdicts carry their evidence") {
  const auto& e = exported();
  const Csv monitors = readCsv(e.dir / "monitors.csv");
  for (const char* column : {"sigma_placement_uSv_h", "z_threshold", "margin"})
    CHECK(std::find(monitors.header.begin(), monitors.header.end(), column) != monitors.header.end());
  const Csv evidence = readCsv(e.dir / "monitor_evidence.csv");
  CHECK(evidence.header == std::vector<std::string>{"id", "offset_m", "dose_uSv_h", "sigma_chainage_m"});
  std::map<std::string, std::size_t> per_monitor;
  for (std::size_t i = 0; i < evidence.rows.size(); ++i) ++per_monitor[evidence.at(i, "id")];
  for (std::size_t i = 0; i < monitors.rows.size(); ++i)
    CHECK(per_monitor[monitors.at(i, "id")] == std::stoul(monitors.at(i, "readings")));
}

TEST_CASE("export: evaluation files when ground truth exists") {
  const auto& e = exported();
  const std::string json = tslam::test::readFile(e.dir / "evaluation.json");
  CHECK_THAT(json, Contains("\"ggo\"") && Contains("\"ate\"") && Contains("\"rpe\"") && Contains("error_vs_distance"));
  const Csv bins = readCsv(e.dir / "error_vs_distance.csv");
  CHECK(bins.header == std::vector<std::string>{"stage", "from_m", "to_m", "count", "rmse_m", "mean_m", "max_m"});
  REQUIRE_FALSE(bins.rows.empty());
  // The GGO trajectory is the truth; the EKF drifts 2 %: ~1 m of error at 50 m.
  for (std::size_t i = 0; i < bins.rows.size(); ++i) {
    if (bins.at(i, "stage") == "ggo") CHECK(std::stod(bins.at(i, "rmse_m")) < 1e-3);
    if (bins.at(i, "stage") == "ekf") CHECK(std::stod(bins.at(i, "rmse_m")) > 0.5);
  }
}

TEST_CASE("export: report.html is one offline file with the plots and the faulty monitors first") {
  const auto& e = exported();
  const std::string html = tslam::test::readFile(e.dir / "report.html");
  CHECK_THAT(html, Contains("<!DOCTYPE html>") && Contains("id=\"verdicts\"") && Contains("id=\"dose_vs_chainage\""));
  CHECK(html.find("http://") == html.find("http://www.w3.org/2000/svg"));  // only the SVG namespace name
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("src=") == std::string::npos);
  const auto table = html.find("id=\"verdicts\"");
  CHECK(html.find(">mon-002<", table) < html.find(">mon-001<", table));
  CHECK(html.find(">mon-001<", table) < html.find(">mon-003<", table));
  CHECK_THAT(html, Contains("faulty (dead)"));
  // The answer comes first, before any table.
  const auto answer = html.find("<p id=\"answer\"");
  REQUIRE(answer != std::string::npos);
  CHECK(answer < html.find("<table"));
  CHECK_THAT(html.substr(answer, 300), Contains("1 monitor suspected faulty: mon-002 (reads 0.000 \xC2\xB5Sv/h"));
}

TEST_CASE("export: bad inputs are errors naming the file") {
  tslam::test::TempDir dir;
  writeSyntheticRun(dir.path());
  SECTION("a missing column in the readings") {
    tslam::test::writeFile(dir / "radiation_readings.csv", "t,counts,dose_rate_uSv_h\n1,5,0.05\n");
    CHECK_THROWS_WITH(exportRun(dir.path()), Contains("radiation_readings.csv:1:") && Contains("'interval_s'"));
  }
  SECTION("a reading after the run") {
    std::ofstream(dir / "radiation_readings.csv", std::ios::app) << "500,5,1,0.05\n";
    CHECK_THROWS_WITH(exportRun(dir.path()), Contains("radiation_readings.csv:") && Contains("outside the run"));
  }
  SECTION("a missing keyframe cloud") {
    fs::remove(dir / "keyframes" / "kf_000042.ply");
    CHECK_THROWS_WITH(exportRun(dir.path()), Contains("kf_000042.ply") && Contains("missing"));
  }
  SECTION("a keyframe table that does not match the trajectory") {
    tslam::test::writeFile(dir / "keyframes.csv", "id,t\n0,1\n");
    CHECK_THROWS_WITH(exportRun(dir.path()), Contains("keyframes.csv:1:") && Contains("'x'"));
  }
}

TEST_CASE("tunnelslam export: writes the outputs to --out, exits 1 on a bad monitor file, 2 on usage") {
  tslam::test::TempDir dir;
  writeSyntheticRun(dir.path() / "run");
  const auto ok =
      tslam::test::runTunnelslam("export --run " + (dir / "run").string() + " --out " + (dir / "out").string());
  INFO(ok.err);
  CHECK(ok.exit_code == 0);
  CHECK_THAT(ok.out, Contains("1/1 faulty flagged"));
  CHECK(fs::exists(dir / "out" / "report.html"));
  CHECK(fs::exists(dir / "out" / "monitors.csv"));
  tslam::test::writeFile(dir / "bad.csv", "id,chainage_m\nm1,10\n");
  const auto bad = tslam::test::runTunnelslam("export --run " + (dir / "run").string() + " --monitors " +
                                              (dir / "bad.csv").string() + " --out " + (dir / "out").string());
  CHECK(bad.exit_code == 1);
  CHECK_THAT(bad.err, Contains("bad.csv:1:") && Contains("reading_uSv_h"));
  CHECK(tslam::test::runTunnelslam("export").exit_code == 2);
}
