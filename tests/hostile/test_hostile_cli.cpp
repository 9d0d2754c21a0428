// The commands on hostile input and faults: no silent success (a result that
// is empty, not finite or inconsistent is a non-zero exit naming why), and
// exit codes that tell an interrupted or incomplete run from a complete one.
#include <sys/resource.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <filesystem>
#include <string>

#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/mcap_writer.hpp"
#include "tslam/hal/log/message_codec.hpp"

using Catch::Matchers::Contains;
using tslam::test::quoted;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;
using tslam::test::writeFile;
namespace fs = std::filesystem;

namespace {

// A CARMEN log of `n` front laser lines (a 2 m circle around a robot moving
// 0.1 m a line), stamped by `stamp_of(i)`.
template <class StampOf>
std::string carmenLog(int n, StampOf stamp_of) {
  std::string log;
  for (int i = 0; i < n; ++i) {
    std::string line = "FLASER 180";
    for (int k = 0; k < 180; ++k) line += " 2.00";
    const std::string x = std::to_string(0.1 * i), stamp = std::to_string(stamp_of(i));
    line += " " + x + " 0 0 " + x + " 0 0 " + stamp + " nohost " + stamp + "\n";
    log += line;
  }
  return log;
}

}  // namespace

TEST_CASE("log info on a summary index wrapping past 2^64 fails naming it (it crashed)") {
  for (const std::string crc : {"", "_crc0"}) {
    const auto path = fs::path(TSLAM_HOSTILE_INPUTS) / ("mcap_chunk_index_wrap" + crc + ".mcap");
    const auto info = runTunnelslam("log info " + quoted(path));
    CHECK(info.exit_code == 1);
    CHECK_THAT(info.err, Contains("lies outside the file"));
  }
}

TEST_CASE("config --check on a folder is an error, not ok") {
  TempDir dir;
  const auto r = runTunnelslam("config --check " + quoted(dir.path()));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("is a directory"));
}

TEST_CASE("an output path with a control character (a stray newline) is refused") {
  TempDir dir;
  const auto r = runTunnelslam("run --out '" + (dir / "abc").string() + "\n' --duration 1 --no-export --quiet");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("control character 0x0a"));
  CHECK(fs::is_empty(dir.path()));
}

TEST_CASE("log recover that recovers nothing fails and leaves no output") {
  TempDir dir;
  writeFile(dir / "junk.mcap", std::string("\x89MCAP0\r\n", 8) + std::string(300, 'x'));
  const auto r = runTunnelslam("log recover " + quoted(dir / "junk.mcap") + " -o " + quoted(dir / "fixed.mcap"));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("nothing recovered"));
  CHECK(!fs::exists(dir / "fixed.mcap"));
}

TEST_CASE("graph optimize with a non-finite chi2 fails and writes nothing") {
  TempDir dir;
  // 1e300 information on a 1e10 m residual: chi2 overflows to inf.
  writeFile(dir / "huge.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1e10 0 0 1e300 0 0 1e300 0 1e300\n");
  const auto r = runTunnelslam("graph optimize " + quoted(dir / "huge.g2o") + " -o " + quoted(dir / "out.g2o"));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("not finite"));
  CHECK(!fs::exists(dir / "out.g2o"));
}

TEST_CASE("a g2o or TUM file cut mid-number is truncated") {
  TempDir dir;
  writeFile(dir / "cut.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 500 0 0 500 0 50");
  const auto g2o = runTunnelslam("graph optimize " + quoted(dir / "cut.g2o"));
  CHECK(g2o.exit_code == 1);
  CHECK_THAT(g2o.err, Contains("cut.g2o:3") && Contains("truncated"));
  writeFile(dir / "gt.tum", "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n3.0 2 0 0 0 0 0 1\n");
  writeFile(dir / "cut.tum", "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n3.0 2 0 0 0 0 0 0.9");
  const auto tum = runTunnelslam("eval ate " + quoted(dir / "gt.tum") + " " + quoted(dir / "cut.tum"));
  CHECK(tum.exit_code == 1);
  CHECK_THAT(tum.err, Contains("cut.tum:3") && Contains("truncated"));
}

TEST_CASE("eval ate --error-vs-distance with a bin per nanometre is refused, not run out of memory") {
  TempDir dir;
  writeFile(dir / "gt.tum", "1.0 0 0 0 0 0 0 1\n2.0 1000 0 0 0 0 0 1\n3.0 2000 0 0 0 0 0 1\n");
  const auto r = runTunnelslam("eval ate " + quoted(dir / "gt.tum") + " " + quoted(dir / "gt.tum") +
                               " --align origin --error-vs-distance 1e-9");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("bins") && Contains("at most 1000000"));
}

TEST_CASE("a CARMEN log whose stamps run backwards, repeat or are shuffled is refused") {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> logs{
      {"reversed.clf", carmenLog(40, [](int i) { return 1000.0 - 0.1 * i; })},
      {"equal.clf", carmenLog(40, [](int) { return 1000.0; })},
      {"shuffled.clf", carmenLog(40, [](int i) { return 1000.0 + 0.1 * ((i * 17) % 40); })},
  };
  for (const auto& [name, text] : logs) {
    INFO(name);
    writeFile(dir / name, text);
    const auto r = runTunnelslam("run --carmen " + quoted(dir / name) + " --out " + quoted(dir / (name + ".run")) +
                                 " --no-export --quiet");
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Contains(name) && Contains("stamps do not run forward"));
  }
}

TEST_CASE("a replay whose every payload fails to decode fails instead of surveying nothing") {
  TempDir dir;
  namespace lg = tslam::hal::log;
  {
    lg::McapWriter writer(dir / "garbage.mcap");
    const auto& spec = lg::sensorChannelSpec(1);
    const auto channel = writer.addChannel({0, writer.addSchema(spec.schema), spec.topic, spec.message_encoding, {}});
    for (std::uint32_t i = 0; i < 50; ++i) {
      const std::uint64_t t = 1'000'000'000ull + i * 10'000'000ull;
      writer.write({channel, i, t, t, {0xde, 0xad, 0xbe, 0xef}});
    }
    writer.close();
  }
  const auto r = runTunnelslam("run --replay " + quoted(dir / "garbage.mcap") + " --out " + quoted(dir / "run") +
                               " --no-export --quiet");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("every one of its 50 sensor messages failed to decode"));
}

TEST_CASE("run refuses a non-empty output folder unless --overwrite (which empties it) or --resume") {
  TempDir dir;
  const std::string run = "run --world room --duration 2 --no-export --quiet --out " + quoted(dir / "out");
  fs::create_directories(dir / "out");
  writeFile(dir / "out" / "keyframe_old.ply", "from an earlier run");
  const auto refused = runTunnelslam(run);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Contains("not empty") && Contains("--overwrite"));
  CHECK(fs::exists(dir / "out" / "keyframe_old.ply"));
  const auto overwritten = runTunnelslam(run + " --overwrite");
  CHECK(overwritten.exit_code == 0);
  CHECK(!fs::exists(dir / "out" / "keyframe_old.ply"));
  CHECK(fs::exists(dir / "out" / "summary.json"));
  CHECK(runTunnelslam(run + " --overwrite --resume").exit_code == 2);
}

TEST_CASE("sim --log on a file-size limit exits 3 and counts only the messages that reached the file") {
  TempDir dir;
  // RLIMIT_FSIZE with SIGXFSZ ignored: write() fails with EFBIG, as a full disk fails with ENOSPC.
  // Both are inherited by the shell and the command std::system starts.
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  rlimit limit = old_limit;
  limit.rlim_cur = 400 * 1024;
  setrlimit(RLIMIT_FSIZE, &limit);
  writeFile(dir / "small_chunks.yaml", "log:\n  chunk_size_bytes: 32768\n  min_free_space_mb: 0\n");
  const auto r = runTunnelslam("sim --world room --duration 20 --config " + quoted(dir / "small_chunks.yaml") +
                               " --out " + quoted(dir / "sim") + " --log " + quoted(dir / "sim" / "field.mcap"));
  setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.err, Contains("field log is incomplete") && Contains("File too large"));
  // What the summary says was written is what recovery finds in the file.
  const auto written_at = r.out.find(" messages written");
  REQUIRE(written_at != std::string::npos);
  const auto number_at = r.out.rfind(' ', written_at - 1) + 1;
  const auto written = std::stoull(r.out.substr(number_at, written_at - number_at));
  const auto recovered = runTunnelslam("log recover " + quoted(dir / "sim" / "field.mcap") + " -o " +
                                       quoted(dir / "fixed.mcap"));
  INFO(r.out + recovered.out + recovered.err);
  REQUIRE(recovered.exit_code == 0);
  CHECK(written > 10);
  CHECK(tslam::hal::log::McapReader(dir / "fixed.mcap").statistics().message_count == written);
}

TEST_CASE("run stopped by SIGINT writes its outputs, marks them partial and exits 130") {
  // Under qemu the start-up alone can outlast the wait: a signal before the
  // handler is installed is ignored (a background job of sh) and the survey runs on.
  if (!std::string(TSLAM_TEST_EMULATOR).empty()) TSLAM_SKIP("signal timing is not reliable under the emulator");
  TempDir dir;
  // The survey makes its output folder once the handler is in place: signal after that.
  const std::string run = (dir / "run").string();
  const std::string command = std::string("sh -c '\"") + TSLAM_TUNNELSLAM_EXE +
                              "\" run --world room --duration 600 --no-export --quiet --out \"" + run + "\" >\"" +
                              (dir / "out").string() + "\" 2>&1 & pid=$!; while [ ! -d \"" + run +
                              "\" ]; do sleep 0.1; done; sleep 2; kill -INT $pid; wait $pid; echo $? >\"" +
                              (dir / "rc").string() + "\"'";
  REQUIRE(std::system(command.c_str()) == 0);
  INFO(tslam::test::readFile(dir / "out"));
  CHECK(std::stoi(tslam::test::readFile(dir / "rc")) == 130);
  CHECK_THAT(tslam::test::readFile(dir / "run" / "summary.json"), Contains("\"stopped_early\": true"));
  CHECK_THAT(tslam::test::readFile(dir / "out"), Contains("stopped by a signal"));
}

TEST_CASE("log export to a full device fails instead of reporting success") {
  TempDir dir;
  namespace lg = tslam::hal::log;
  {
    lg::McapWriter writer(dir / "imu.mcap");
    const auto& spec = lg::sensorChannelSpec(1);
    const auto channel = writer.addChannel({0, writer.addSchema(spec.schema), spec.topic, spec.message_encoding, {}});
    for (std::uint32_t i = 0; i < 20; ++i) {
      tslam::hal::ImuSample s;
      s.stamp = tslam::hal::timeFromNanoseconds(1'000'000'000 + i * 10'000'000LL);
      const auto t = static_cast<std::uint64_t>(tslam::hal::toNanoseconds(s.stamp));
      writer.write({channel, i, t, t, lg::encodeMessage(s)});
    }
    writer.close();
  }
  if (!fs::exists("/dev/full")) TSLAM_SKIP("no /dev/full");
  const auto r = runTunnelslam("log export " + quoted(dir / "imu.mcap") + " --channel imu -o /dev/full");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("failed"));
}
