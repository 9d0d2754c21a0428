#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using Catch::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;
using tslam::test::writeFile;

namespace {

using tslam::test::quoted;

// Four poses one second apart: (0,0,0), (1,0,0), (2,0,90deg), (2,1,90deg).
const char* kEstimate =
    "# timestamp tx ty tz qx qy qz qw\n"
    "100.0 0 0 0 0 0 0 1\n"
    "101.0 1 0 0 0 0 0 1\n"
    "102.0 2 0 0 0 0 0.7071067811865476 0.7071067811865476\n"
    "103.0 2 1 0 0 0 0.7071067811865476 0.7071067811865476\n";

// The same path with the y of the poses off by 0, 0.1, 0.2, 0.5 m.
const char* kTruth =
    "100.0 0 0 0 0 0 0 1\n"
    "101.0 1 0.1 0 0 0 0 1\n"
    "102.0 2 0.2 0 0 0 0.7071067811865476 0.7071067811865476\n"
    "103.0 2 1.5 0 0 0 0.7071067811865476 0.7071067811865476\n";

const char* kRelations =
    "100.000000 101.000000 1.1 0 0 0 0 0\n"
    "101.000000 102.000000 1.0 0.2 0 0 0 1.5707963268\n"
    "100.000000 103.000000 2.0 1.0 0 0 0 1.3962634016\n"
    "102.000000 103.000000 1.0 0 0 0 0 0\n";

}  // namespace

TEST_CASE("eval relations prints the relation metric as text and as JSON") {
  TempDir dir;
  writeFile(dir / "est.tum", kEstimate);
  writeFile(dir / "r.relations", kRelations);
  const auto text = runTunnelslam("eval relations " + quoted(dir / "est.tum") + " " + quoted(dir / "r.relations"));
  CHECK(text.exit_code == 0);
  CHECK_THAT(text.out, Contains("relations: 4 of 4 used") && Contains("translational error [m]:      0.075000 +/- ") &&
                           Contains("rotational error [deg]:       2.500000 +/- 4.330127"));
  const auto js =
      runTunnelslam("eval relations " + quoted(dir / "est.tum") + " " + quoted(dir / "r.relations") + " --json");
  REQUIRE(js.exit_code == 0);
  const auto j = nlohmann::json::parse(js.out);
  CHECK(j["used"] == 4);
  CHECK(j["translation_m"]["mean"].get<double>() == Approx(0.075));
  CHECK(j["translation_squared_m2"]["mean"].get<double>() == Approx(0.0125));
  CHECK(j["rotation_squared_deg2"]["mean"].get<double>() == Approx(25.0));
}

TEST_CASE("eval ate with and without alignment, text and JSON, error versus distance") {
  TempDir dir;
  writeFile(dir / "gt.tum", kTruth);
  writeFile(dir / "est.tum", kEstimate);
  const auto none = runTunnelslam("eval ate " + quoted(dir / "gt.tum") + " " + quoted(dir / "est.tum") +
                                  " --align none --json --error-vs-distance 1.5");
  REQUIRE(none.exit_code == 0);
  const auto j = nlohmann::json::parse(none.out);
  CHECK(j["alignment"] == "none");
  CHECK(j["poses"] == 4);
  CHECK(j["translation_m"]["mean"].get<double>() == Approx(0.2));
  CHECK(j["translation_m"]["rmse"].get<double>() == Approx(std::sqrt(0.30 / 4)));
  CHECK(j["translation_m"]["max"].get<double>() == Approx(0.5));
  CHECK(j["error_vs_distance"].size() >= 2);
  const auto se3 = runTunnelslam("eval ate " + quoted(dir / "gt.tum") + " " + quoted(dir / "est.tum"));
  CHECK(se3.exit_code == 0);
  CHECK_THAT(se3.out,
             Contains("ATE (se3 alignment): 4 poses, 0 without ground truth") && Contains("translation [m]: rmse"));
}

TEST_CASE("eval rpe over a time delta") {
  TempDir dir;
  writeFile(dir / "gt.tum", kTruth);
  writeFile(dir / "est.tum", kEstimate);
  const auto r = runTunnelslam("eval rpe " + quoted(dir / "gt.tum") + " " + quoted(dir / "est.tum") +
                               " --delta 3 --unit s --json");
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["translation_m"]["count"] == 1);
  CHECK(j["translation_m"]["mean"].get<double>() == Approx(0.5));  // 100 s -> 103 s: y 1.5 vs 1.0
}

TEST_CASE("eval: bad input is exit 1 naming the file and line, bad usage is exit 2") {
  TempDir dir;
  writeFile(dir / "est.tum", kEstimate);
  writeFile(dir / "bad.tum", "100.0 0 0 0 0 0 0 1\n101.0 1 0 0\n");
  const auto bad = runTunnelslam("eval ate " + quoted(dir / "bad.tum") + " " + quoted(dir / "est.tum"));
  CHECK(bad.exit_code == 1);
  CHECK_THAT(bad.err, Contains("bad.tum:2: expected 8 fields"));
  const auto missing = runTunnelslam("eval relations " + quoted(dir / "est.tum") + " " + quoted(dir / "none.rel"));
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.err, Contains("none.rel: cannot open"));
  CHECK(runTunnelslam("eval").exit_code == 2);
  CHECK(runTunnelslam("eval ate " + quoted(dir / "est.tum") + " " + quoted(dir / "est.tum") + " --align bogus")
            .exit_code == 2);
  CHECK(runTunnelslam("eval rpe " + quoted(dir / "est.tum") + " " + quoted(dir / "est.tum")).exit_code == 2);
  for (const char* cmd : {"eval", "eval relations", "eval ate", "eval rpe"}) {
    INFO(cmd);
    const auto help = runTunnelslam(std::string(cmd) + " --help");
    CHECK(help.exit_code == 0);
    CHECK_THAT(help.out, Contains("Usage"));
  }
}
