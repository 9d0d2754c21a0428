// tunnelslam bench estimation --vo-record / --vo-replay on a short stretch
// of the ring: a replay feeds the filter what the live camera pass fed it
// (same increments, same filter result), and a bad record is refused naming
// the file and line.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.hpp"

using Catch::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;

namespace {

using tslam::test::quoted;

// The wheel+IMU+VO combination of a `bench estimation --json` run.
nlohmann::json visualCombination(const nlohmann::json& bench) {
  for (const auto& c : bench["combinations"])
    if (c["name"] == "wheel+imu+vo") return c;
  FAIL("no wheel+imu+vo combination in the bench output");
  return {};
}

std::size_t linesIn(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// 20 m: long enough for the NEES, which is sampled after the first 10 s.
const std::string kShortBench = "bench estimation --json --distance 20 --seed 3 ";

}  // namespace

TEST_CASE("bench estimation: a VO replay feeds the filter what the live camera pass did") {
  TempDir dir;
  const auto record = dir / "vo.csv";
  const auto live = runTunnelslam(kShortBench + "--vo-record " + quoted(record));
  INFO(live.out << live.err);
  REQUIRE(live.exit_code == 0);
  const auto live_vo = visualCombination(nlohmann::json::parse(live.out));
  const auto estimates = live_vo["vo_estimates"].get<std::size_t>();
  REQUIRE(estimates > 50);
  CHECK(linesIn(record) == estimates + 1);  // header + one line per increment

  const auto replay = runTunnelslam(kShortBench + "--vo-replay " + quoted(record));
  INFO(replay.out << replay.err);
  REQUIRE(replay.exit_code == 0);
  const auto bench = nlohmann::json::parse(replay.out);
  CHECK(bench["vo_replayed"] == true);
  const auto replay_vo = visualCombination(bench);
  CHECK(replay_vo["sensors"]["vo"]["accepted"] == live_vo["sensors"]["vo"]["accepted"]);
  REQUIRE(live_vo["nees"]["samples"].get<int>() > 0);
  CHECK(replay_vo["nees"]["samples"] == live_vo["nees"]["samples"]);
  CHECK(replay_vo["nees"]["mean"].get<double>() == Approx(live_vo["nees"]["mean"].get<double>()).epsilon(1e-6));
  CHECK(replay_vo["driven_m"].get<double>() == Approx(live_vo["driven_m"].get<double>()));
}

TEST_CASE("bench estimation: a bad VO record is refused naming the file and line") {
  TempDir dir;
  const auto record = dir / "vo.csv";
  SECTION("a truncated line") {
    tslam::test::writeFile(record, "header\n100,200,0.1,0,0\n");
    const auto r = runTunnelslam(kShortBench + "--vo-replay " + quoted(record));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Contains(record.string() + " line 2: expected 2 stamps and 50 numbers"));
  }
  SECTION("no increments") {
    tslam::test::writeFile(record, "header\n");
    const auto r = runTunnelslam(kShortBench + "--vo-replay " + quoted(record));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Contains(record.string() + ": no VO increments"));
  }
  SECTION("a missing file is a usage error") {
    CHECK(runTunnelslam(kShortBench + "--vo-replay " + quoted(dir / "absent.csv")).exit_code == 2);
  }
}
