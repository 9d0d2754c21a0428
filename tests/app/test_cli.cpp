#include <catch2/catch.hpp>

#include "test_support.hpp"

using Catch::Contains;
using tslam::test::runTunnelslam;

TEST_CASE("tunnelslam --help succeeds and lists the subcommands") {
  const auto r = runTunnelslam("--help");
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("config") && Contains("version"));
}

TEST_CASE("tunnelslam --version names the build and the optional backends") {
  const auto r = runTunnelslam("--version");
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("tunnelslam 0.") && Contains("build type:") && Contains("compiler:") &&
                        Contains("libgpiod") && Contains("RealSense D4xx"));
}

TEST_CASE("no subcommand or an unknown one is a usage error (exit 2)") {
  CHECK(runTunnelslam("").exit_code == 2);
  CHECK(runTunnelslam("frobnicate").exit_code == 2);
  CHECK(runTunnelslam("config --no-such-flag").exit_code == 2);
  CHECK(runTunnelslam("config").exit_code == 2);
}

TEST_CASE("a number out of its range is a usage error that says what the option wants") {
  const auto zero = runTunnelslam("sim --duration 0");
  CHECK(zero.exit_code == 2);
  CHECK_THAT(zero.err, Contains("--duration: must be > 0, got 0"));
  CHECK_THAT(zero.err, !Contains("1797693"));  // not CLI11's range up to DBL_MAX
  for (const char* bad : {"inf", "nan", "3x"}) {
    const auto r = runTunnelslam(std::string("sim --duration ") + bad);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Contains(std::string("'") + bad + "' is not a finite number"));
  }
  const auto negative = runTunnelslam("export --tolerance -1");
  CHECK(negative.exit_code == 2);
  CHECK_THAT(negative.err, Contains("--tolerance: must be >= 0, got -1"));
}

TEST_CASE("every subcommand has --help") {
  for (const char* cmd : {"config", "version"}) {
    INFO(cmd);
    const auto r = runTunnelslam(std::string(cmd) + " --help");
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.out, Contains("Usage"));
  }
}

TEST_CASE("config --print-defaults prints a file that config --check accepts") {
  tslam::test::TempDir dir;
  const auto printed = runTunnelslam("config --print-defaults");
  REQUIRE(printed.exit_code == 0);
  tslam::test::writeFile(dir / "defaults.yaml", printed.out);
  const auto checked = runTunnelslam("config --check '" + (dir / "defaults.yaml").string() + "'");
  CHECK(checked.exit_code == 0);
  CHECK_THAT(checked.out, Contains(": ok"));
}

TEST_CASE("config --check on a bad file fails (exit 1) naming the key and line") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "bad.yaml", "run:\n  seed: 1\n  sed: 2\n");
  const auto r = runTunnelslam("config --check '" + (dir / "bad.yaml").string() + "'");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("bad.yaml:3: unknown key 'run.sed'"));
}
