// tunnelslam run --carmen on a short excerpt of a real log (the first lines
// of the Intel Research Lab log; skipped visibly when the data is absent),
// then eval relations on what it wrote; and the CLI's errors on bad logs.
#include <bzlib.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "test_support.hpp"
#include "tslam/app/config.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"

using Catch::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;
using tslam::test::writeFile;

namespace {

using tslam::test::quoted;

// The first `count` lines of a bzip2-compressed text file.
std::string firstLines(const std::filesystem::path& path, std::size_t count) {
  BZFILE* file = BZ2_bzopen(path.c_str(), "rb");
  REQUIRE(file != nullptr);
  std::string text;
  std::size_t lines = 0;
  char buffer[1 << 16];
  for (int n; lines < count && (n = BZ2_bzread(file, buffer, sizeof buffer)) > 0;)
    for (int i = 0; i < n && lines < count; ++i) {
      text.push_back(buffer[i]);
      lines += buffer[i] == '\n';
    }
  BZ2_bzclose(file);
  return text;
}

std::size_t countLines(const std::string& text) {
  std::size_t n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// Lines that are not '#' comments (a TUM file's poses).
std::size_t countPoses(const std::string& text) {
  std::size_t n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) n += !line.empty() && line[0] != '#';
  return n;
}

}  // namespace

TEST_CASE(
    "run --carmen on a real log excerpt: a pose per scan, summary, map image, bad lines by number; eval relations "
    "scores it") {
  const auto data = tslam::test::dataDir();
  const auto intel = data ? *data / "sequences/radish_2d/intel.clf.bz2" : std::filesystem::path{};
  if (!data || !std::filesystem::exists(intel)) TSLAM_SKIP("sequences/radish_2d/intel.clf.bz2 not in the data folder");
  TempDir dir;
  // About 150 s of the log (the robot leaves its first room), then a malformed line.
  std::string text = firstLines(intel, 2400);
  const std::size_t bad_line = countLines(text) + 1;
  text += "FLASER 180 1.0 x.5\n";
  writeFile(dir / "excerpt.clf", text);
  const auto contents = tslam::hal::carmen::parseLogText(text, "excerpt");
  std::set<tslam::hal::Time> scan_stamps;
  for (const auto& l : contents.lasers) scan_stamps.insert(l.stamp);
  REQUIRE(scan_stamps.size() > 600);

  const auto run = runTunnelslam("run --carmen " + quoted(dir / "excerpt.clf") + " --out " + quoted(dir / "run") +
                                 " --no-export --quiet");
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("keyframes"));
  const auto summary = nlohmann::json::parse(tslam::test::readFile(dir / "run/summary.json"));
  // With the survey's relative gate on the odometry's sigmas, 8 of these 88
  // increments were thrown away; the planar defaults keep the absolute limits only.
  CHECK(summary["sms"]["rejected_ekf_disagreement"] == 0);
  const auto keyframes = summary["keyframes"].get<std::size_t>();
  CHECK(keyframes > 10);
  const auto trajectory = tslam::test::readFile(dir / "run/trajectory_ggo.tum");
  CHECK(countPoses(trajectory) == scan_stamps.size());
  CHECK(countPoses(tslam::test::readFile(dir / "run/trajectory_ggo_keyframes.tum")) == keyframes);
  CHECK(std::filesystem::file_size(dir / "run/map.png") > 1000);
  CHECK(std::filesystem::file_size(dir / "run/map_odometry.png") > 1000);
  const auto carmen = nlohmann::json::parse(tslam::test::readFile(dir / "run/carmen.json"));
  REQUIRE(carmen["bad_lines"].size() == 1);
  CHECK(carmen["bad_lines"][0]["line"] == bad_line);
  CHECK(carmen["scan_poses"]["matched"].get<std::size_t>() > carmen["scan_poses"]["odometry"].get<std::size_t>());

  // Relations between consecutive scans from the log's own odometry: every
  // scan must have a pose at its stamp for all of them to be used.
  std::ostringstream relations;
  relations.precision(9);
  const auto& lasers = contents.lasers;
  std::size_t written = 0;
  for (std::size_t i = 1; i < lasers.size(); ++i) {
    if (lasers[i].stamp == lasers[i - 1].stamp) continue;
    const Eigen::Isometry3d T = tslam::hal::carmen::toIsometry(*lasers[i - 1].odom_robot).inverse() *
                                tslam::hal::carmen::toIsometry(*lasers[i].odom_robot);
    relations << std::fixed << tslam::hal::toSeconds(lasers[i - 1].stamp) << " "
              << tslam::hal::toSeconds(lasers[i].stamp) << " " << T.translation().x() << " " << T.translation().y()
              << " 0 0 0 " << std::atan2(T.linear()(1, 0), T.linear()(0, 0)) << "\n";
    ++written;
  }
  writeFile(dir / "odometry.relations", relations.str());
  const auto scored = runTunnelslam("eval relations " + quoted(dir / "run/trajectory_ggo.tum") + " " +
                                    quoted(dir / "odometry.relations") + " --json");
  INFO(scored.out << scored.err);
  REQUIRE(scored.exit_code == 0);
  const auto j = nlohmann::json::parse(scored.out);
  CHECK(j["used"] == written);
  // Scan matching corrects odometry, it does not replace it: consecutive scans agree to centimetres.
  CHECK(j["translation_m"]["mean"].get<double>() < 0.05);
}

TEST_CASE("run --carmen: what --config sets wins over the planar defaults") {
  const auto data = tslam::test::dataDir();
  const auto intel = data ? *data / "sequences/radish_2d/intel.clf.bz2" : std::filesystem::path{};
  if (!data || !std::filesystem::exists(intel)) TSLAM_SKIP("sequences/radish_2d/intel.clf.bz2 not in the data folder");
  TempDir dir;
  writeFile(dir / "excerpt.clf", firstLines(intel, 400));
  // The planar defaults: 5 neighbours, 5 cm voxels; the file: 3 neighbours.
  writeFile(dir / "mine.yaml", "graph:\n  neighbours:\n    k: 3\n");
  const auto run = runTunnelslam("run --carmen " + quoted(dir / "excerpt.clf") + " --config " +
                                 quoted(dir / "mine.yaml") + " --out " + quoted(dir / "run") + " --no-export --quiet");
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  const tslam::app::Config ran = tslam::app::loadConfig(dir / "run/config.yaml");
  CHECK(ran.graph.neighbours.k == 3);                        // the file's
  CHECK(ran.registration.sampling.voxel_m == Approx(0.05));  // the planar default, which the file does not set
  CHECK(ran.run.out_dir == (dir / "run").string());          // the command line's
}

TEST_CASE("run --carmen: a missing log is a usage error, an unreadable one fails naming it") {
  TempDir dir;
  const auto missing = runTunnelslam("run --carmen " + quoted(dir / "nope.clf") + " --out " + quoted(dir / "run"));
  CHECK(missing.exit_code == 2);
  writeFile(dir / "broken.clf.bz2", std::string("BZh9") + std::string(64, '\x17'));
  const auto broken = runTunnelslam("run --carmen " + quoted(dir / "broken.clf.bz2") + " --out " + quoted(dir / "run") +
                                    " --no-export --quiet");
  CHECK(broken.exit_code == 1);
  CHECK_THAT(broken.err, Contains("CARMEN log") && Contains("broken.clf.bz2"));
}
