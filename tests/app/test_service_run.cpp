// `tunnelslam run` as the onboard service, as a child process: SIGTERM mid-run
// writes the outputs (stopped_early) and tells systemd READY / WATCHDOG /
// STOPPING over a real notify socket; a second signal exits at once; a failed
// self-test exits 1 naming the device; --resume continues an interrupted
// survey from its checkpoint, and so does the unit's own command line when
// systemd starts it again.
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "emulation.hpp"
#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/resume.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace tslam;

namespace {

// Waits until `done` holds or `timeout` passes.
template <class Predicate>
bool waitFor(Predicate done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

std::size_t filesIn(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

// An abstract-namespace datagram socket standing in for systemd's.
class NotifySocket {
 public:
  NotifySocket() {
    std::random_device rd;
    name_ = "@tslam-test-run-" + std::to_string(rd());
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path + 1, name_.data() + 1, name_.size() - 1);
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&address),
                   static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name_.size())) == 0);
    timeval tv{0, 20000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }
  ~NotifySocket() { ::close(fd_); }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  const std::string& name() const { return name_; }
  // Every datagram received so far (non-blocking after a short wait).
  std::vector<std::string> drain() {
    char buffer[4096];
    for (ssize_t n; (n = ::recv(fd_, buffer, sizeof(buffer), 0)) > 0;)
      received_.emplace_back(buffer, static_cast<std::size_t>(n));
    return received_;
  }

 private:
  std::string name_;
  int fd_ = -1;
  std::vector<std::string> received_;
};

std::size_t countStartingWith(const std::vector<std::string>& messages, const std::string& prefix) {
  return static_cast<std::size_t>(
      std::count_if(messages.begin(), messages.end(), [&](const std::string& m) { return m.rfind(prefix, 0) == 0; }));
}

nlohmann::json readJson(const fs::path& path) { return nlohmann::json::parse(test::readFile(path)); }

// What systemd runs on every start: the unit's ExecStart after the binary,
// with the test's configuration in place of /etc/tunnelslam/tunnelslam.yaml.
std::vector<std::string> unitRunArguments(const fs::path& config) {
  std::istringstream unit(test::readFile(test::sourceDir() / "app/systemd/tunnelslam.service.in"));
  for (std::string line; std::getline(unit, line);) {
    if (line.rfind("ExecStart=", 0) != 0) continue;
    std::istringstream words(line.substr(std::string("ExecStart=").size()));
    std::vector<std::string> args;
    for (std::string word; words >> word;)
      args.push_back(word == "/etc/tunnelslam/tunnelslam.yaml" ? config.string() : word);
    REQUIRE(args.size() > 1);
    args.erase(args.begin());  // the installed binary: the built one runs instead
    return args;
  }
  FAIL("the unit has no ExecStart");
  return {};
}

// Under an emulator everything is ~10x slower.
const auto kSlow = test::underEmulator() ? 10 : 1;

}  // namespace

TEST_CASE("service run: SIGTERM mid-run writes the outputs, systemd hears READY, WATCHDOG and STOPPING") {
  test::TempDir dir;
  NotifySocket notify;
  test::ChildProcess run({"run", "--duration", "300", "--no-export", "--quiet", "--out", (dir / "out").string()},
                         dir / "log", {"NOTIFY_SOCKET=" + notify.name(), "WATCHDOG_USEC=400000"});
  // Mid-run: a few keyframes are on disk. The socket is read all along, as
  // systemd does: its kernel queue holds only 10 datagrams.
  const bool progressed = waitFor(
      [&] {
        notify.drain();
        return filesIn(dir / "out" / "keyframes") >= 5;
      },
      60s * kSlow);
  INFO(test::readFile(dir / "log"));
  REQUIRE(progressed);
  run.signal(SIGTERM);
  std::optional<int> code;
  waitFor(
      [&] {
        notify.drain();
        return (code = run.wait(0ms)).has_value();
      },
      60s * kSlow);
  INFO(test::readFile(dir / "log"));
  REQUIRE(code);
  CHECK(*code == 130);  // stopped by a signal, every output written (docs/formats.md, exit codes)
  const auto summary = readJson(dir / "out" / "summary.json");
  CHECK(summary["stopped_early"] == true);
  CHECK(summary["duration_s"].get<double>() < 250.0);
  CHECK(summary["keyframes"].get<int>() >= 5);
  const auto ggo = app::eval::readTumTrajectory(dir / "out" / "trajectory_ggo.tum");
  CHECK(ggo.size() == summary["keyframes"].get<std::size_t>());
  CHECK(fs::exists(dir / "out" / "graph.g2o"));
  const auto messages = notify.drain();
  REQUIRE(!messages.empty());
  CHECK(messages.front() == "READY=1\nSTATUS=surveying");
  CHECK(countStartingWith(messages, "WATCHDOG=1") >= 1);
  CHECK(countStartingWith(messages, "STOPPING=1") == 1);
}

TEST_CASE("service run: a second signal exits at once") {
  test::TempDir dir;
  test::ChildProcess run({"run", "--duration", "300", "--no-export", "--quiet", "--out", (dir / "out").string()},
                         dir / "log");
  REQUIRE(waitFor([&] { return filesIn(dir / "out" / "keyframes") >= 2; }, 60s * kSlow));
  // Both signals reach the run together, so its clean stop (tens of ms this
  // early) cannot complete between them: stopped, then a SIGTERM and a
  // SIGINT (a second SIGTERM pending beside the first would merge into it),
  // then continued.
  run.signal(SIGSTOP);
  run.signal(SIGTERM);
  run.signal(SIGINT);
  run.signal(SIGCONT);
  const auto code = run.wait(5s * kSlow);
  REQUIRE(code);
  CHECK(*code == 130);
}

TEST_CASE("service run: a failed self-test exits 1 naming the device and its blink code") {
  test::TempDir dir;
  // A VLP-16 that sends nothing (a free UDP port on loopback).
  test::writeFile(dir / "robot.yaml",
                  "run:\n  out_dir: " + (dir / "out").string() +
                      "\nbackends:\n  lidar: vlp16\n  vlp16:\n    bind_address: 127.0.0.1\n    port: 0\n"
                      "service:\n  device_timeout_s: 0.5\n  failure_blink_s: 0\n  min_free_disk_mb: 1\n");
  test::ChildProcess run({"run", "--config", (dir / "robot.yaml").string(), "--self-test", "--no-export", "--quiet"},
                         dir / "log");
  const auto code = run.wait(30s * kSlow);
  const std::string log = test::readFile(dir / "log");
  INFO(log);
  REQUIRE(code);
  CHECK(*code == 1);
  CHECK_THAT(log, Catch::Contains("self-test FAILED (blink code 6)"));
  CHECK_THAT(log, Catch::Contains("self-test failed: lidar"));
  const auto report = readJson(dir / "out" / "self_test.json");
  CHECK(report["ok"] == false);
  CHECK(report["blink_code"] == 6);
}

TEST_CASE("service run: --resume continues an interrupted survey from its checkpoint") {
  test::TempDir dir;
  const fs::path out = dir / "out";
  test::writeFile(dir / "c.yaml", "service:\n  checkpoint_interval_s: 3\n");
  const std::vector<std::string> common{"run",   "--config",  (dir / "c.yaml").string(), "--no-export", "--quiet",
                                        "--out", out.string()};
  auto first_args = common;
  first_args.insert(first_args.end(), {"--duration", "8"});
  test::ChildProcess first(first_args, dir / "log1");
  REQUIRE(first.wait(120s * kSlow) == std::optional(0));
  // A crash after the last checkpoint leaves it incomplete: make it so.
  auto checkpoint = app::readCheckpoint(app::checkpointPath(out));
  REQUIRE(checkpoint);
  CHECK(checkpoint->complete);
  checkpoint->complete = false;
  // As if the first segment had been anchored at doors: the resumed one
  // starts from that calibration, not from 1 (8 + 6 s reach no door).
  CHECK(checkpoint->odometry_scale.odometry_m == 0.0);
  checkpoint->odometry_scale = {1004.0, 1000.0};
  app::writeCheckpoint(app::checkpointPath(out), *checkpoint);
  const auto first_ggo = app::eval::readTumTrajectory(out / "trajectory_ggo.tum");

  auto second_args = common;
  second_args.insert(second_args.end(), {"--duration", "14", "--resume"});
  test::ChildProcess second(second_args, dir / "log2");
  const auto code = second.wait(120s * kSlow);
  const std::string log = test::readFile(dir / "log2");
  INFO(log);
  REQUIRE(code == std::optional(0));
  CHECK_THAT(log, Catch::Contains("resuming segment 0"));
  CHECK_THAT(log, Catch::Contains("(resumed, segment 1)"));
  CHECK(readJson(out / "summary.json")["segment"] == 1);
  CHECK(readJson(out / "summary.json")["odometry_scale"].get<double>() == Approx(1.004));
  CHECK(app::readCheckpoint(app::checkpointPath(out))->odometry_scale.graph_m == 1004.0);
  CHECK(fs::exists(out / "segments" / "0" / "trajectory_ggo.tum"));
  const auto resumed = app::eval::readTumTrajectory(out / "trajectory_ggo.tum");
  REQUIRE(resumed.size() >= 3);
  // The new segment starts after the checkpoint, at the checkpoint's pose.
  CHECK(resumed.front().stamp > checkpoint->stamp);
  CHECK((resumed.front().T_world_robot.translation() - checkpoint->T_world_robot.translation()).norm() < 1.0);
  // ... and stays on the true path (the simulator's ground truth of the second run).
  const auto truth = app::eval::readTumTrajectory(out / "sim" / "groundtruth.tum");
  for (const auto& pose : {resumed.front(), resumed.back()}) {
    const auto T_true = app::eval::poseAt(truth, pose.stamp, {});
    REQUIRE(T_true);
    CHECK((T_true->translation() - pose.T_world_robot.translation()).norm() < 1.0);
  }
  // The whole survey: the first segment up to its checkpoint, then the second.
  const auto survey = app::eval::readTumTrajectory(out / "trajectory_ggo_survey.tum");
  CHECK(survey.size() > resumed.size());
  CHECK(survey.front().stamp == first_ggo.front().stamp);
  CHECK(survey.back().stamp == resumed.back().stamp);
}

TEST_CASE("service run: started again after a stop, the unit's command line resumes the survey in its folder") {
  test::TempDir dir;
  const fs::path out = dir / "out";
  test::writeFile(dir / "robot.yaml", "run:\n  out_dir: " + out.string() +
                                          "\nsim:\n  duration_s: 300\n"
                                          "service:\n  checkpoint_interval_s: 2\n  min_free_disk_mb: 1\n");
  const std::vector<std::string> args = unitRunArguments(dir / "robot.yaml");
  REQUIRE(std::find(args.begin(), args.end(), "--service") != args.end());
  // One start of the unit, stopped by systemd (SIGTERM) once it has
  // checkpointed after `started` (a file its start makes) exists, and gone
  // far enough (> 10 m: 20 keyframes) for the export's evaluation.
  const auto startAndStop = [&](const fs::path& log, const fs::path& started) {
    test::ChildProcess run(args, log);
    const bool progressed = waitFor(
        [&] { return fs::exists(started) && filesIn(out / "keyframes") >= 20 && fs::exists(app::checkpointPath(out)); },
        60s * kSlow);
    INFO(test::readFile(log));
    REQUIRE(progressed);
    run.signal(SIGTERM);
    const auto code = run.wait(120s * kSlow);
    INFO(test::readFile(log));
    REQUIRE(code);
    CHECK(*code == 130);  // the unit's SuccessExitStatus
  };
  startAndStop(dir / "log1", out / "self_test.json");
  CHECK(readJson(out / "summary.json")["stopped_early"] == true);
  const auto checkpoint = app::readCheckpoint(app::checkpointPath(out));
  REQUIRE(checkpoint);
  CHECK_FALSE(checkpoint->complete);

  // The next start finds the folder full of the first segment: it continues
  // it rather than refusing the folder (or starting the survey over).
  startAndStop(dir / "log2", out / "segments" / "0" / "resume.json");  // moved aside: the start has resumed
  const std::string log = test::readFile(dir / "log2");
  INFO(log);
  CHECK_THAT(log, !Catch::Contains("not empty"));
  CHECK_THAT(log, Catch::Contains("resuming segment 0"));
  CHECK(readJson(out / "summary.json")["segment"] == 1);
  CHECK(fs::exists(out / "segments" / "0" / "trajectory_ggo.tum"));
  const auto resumed = app::eval::readTumTrajectory(out / "trajectory_ggo.tum");
  REQUIRE(!resumed.empty());
  CHECK(resumed.front().stamp > checkpoint->stamp);
}
