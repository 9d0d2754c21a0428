#include <catch2/catch.hpp>

#include "test_support.hpp"
#include "tslam/app/config.hpp"

using namespace tslam::app;
using Catch::Contains;

namespace {
std::vector<std::string> problemsOf(const std::string& yaml) {
  try {
    parseConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.problems();
  }
  return {};
}
}  // namespace

TEST_CASE("an empty file gives the documented defaults") {
  const Config c = parseConfig("", "empty.yaml");
  CHECK(c.run.out_dir == "tunnelslam-run");
  CHECK(c.run.seed == 1);
  CHECK(c.backends.lidar == "sim");
}

TEST_CASE("values given in the file override the defaults") {
  const Config c = parseConfig("run:\n  seed: 42\n  duration_s: 12.5\n  out_dir: /tmp/x\n", "t.yaml");
  CHECK(c.run.seed == 42);
  CHECK(c.run.duration_s == 12.5);
  CHECK(c.run.out_dir == "/tmp/x");
}

TEST_CASE("a file laid over a base keeps the base where it is silent") {
  Config base;
  base.run.seed = 7;
  base.graph.neighbours.k = 9;
  const Config c = parseConfig("graph:\n  neighbours:\n    k: 3\n", "t.yaml", base);
  CHECK(c.graph.neighbours.k == 3);
  CHECK(c.run.seed == 7);
  CHECK(c.run.out_dir == "tunnelslam-run");
}

TEST_CASE("the printed defaults parse back to the defaults") {
  const std::string text = defaultConfigYaml();
  CHECK_THAT(text, Contains("# seed of every random choice"));
  const Config c = parseConfig(text, "defaults.yaml");
  CHECK(toYaml(c) == toYaml(Config{}));
}

TEST_CASE("an unknown key is an error naming the key and its line") {
  const auto p = problemsOf("run:\n  seed: 3\n  sede: 4\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "test.yaml:3: unknown key 'run.sede'");
}

TEST_CASE("an unknown section is an error") {
  const auto p = problemsOf("rnu:\n  seed: 3\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "test.yaml:1: unknown key 'rnu'");
}

TEST_CASE("a wrong type is an error naming the key, the line and what was expected") {
  const auto p = problemsOf("run:\n  seed: abc\n");
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0], Contains("test.yaml:2:") && Contains("'run.seed'") && Contains("non-negative integer") &&
                       Contains("'abc'"));
  CHECK_THAT(problemsOf("run:\n  duration_s: fast\n").at(0), Contains("expected a number"));
  CHECK_THAT(problemsOf("run:\n  seed: -1\n").at(0), Contains("non-negative"));
  CHECK_THAT(problemsOf("run: 5\n").at(0), Contains("'run': expected a mapping"));
  CHECK_THAT(problemsOf("run:\n  out_dir: [a, b]\n").at(0), Contains("expected a single value"));
}

TEST_CASE("an out-of-range value is an error naming the range") {
  const auto p = problemsOf("run:\n  duration_s: -3\n");
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0], Contains("test.yaml:2:") && Contains("'run.duration_s'") && Contains("out of range [0, inf]"));
  CHECK_THAT(problemsOf("run:\n  duration_s: .nan\n").at(0), Contains("finite"));
}

TEST_CASE("a choice outside its list is an error listing the choices") {
  const auto p = problemsOf("backends:\n  lidar: velodyne9000\n");
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0], Contains("'backends.lidar'") && Contains("'velodyne9000' is not one of: sim"));
}

TEST_CASE("every problem in a file is reported at once") {
  const auto p = problemsOf("run:\n  seed: x\n  duration_s: -1\nextra: 1\n");
  CHECK(p.size() == 3);
}

TEST_CASE("invalid YAML and non-mapping files are errors with a line") {
  CHECK_THAT(problemsOf("run: [1, 2\n").at(0), Contains("test.yaml:") && Contains("invalid YAML"));
  CHECK_THAT(problemsOf("- a\n- b\n").at(0), Contains("expected a mapping of sections"));
}

TEST_CASE("a missing file is an error naming it") {
  CHECK_THROWS_WITH(loadConfig("/nonexistent/cfg.yaml"), Contains("/nonexistent/cfg.yaml") && Contains("cannot open"));
}
