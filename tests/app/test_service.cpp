// The onboard service's parts: the sd_notify datagrams over a real AF_UNIX
// socket (path and abstract), the watchdog that pings only while the survey
// makes progress, the self-test's checks (each failing device), the blink
// codes, and the resume checkpoint.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstring>
#include <random>
#include <thread>

#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/resume.hpp"
#include "tslam/app/sd_notify.hpp"
#include "tslam/app/self_test.hpp"
#include "tslam/app/service.hpp"
#include "tslam/app/status_blink.hpp"
#include "tslam/hal/devices/device_source.hpp"
#include "tslam/hal/scripted_device.hpp"

using namespace tslam;
using namespace tslam::app;
using namespace tslam::app::service;
using namespace std::chrono_literals;

namespace {

// A bound datagram socket standing in for systemd's notify socket.
class NotifySocket {
 public:
  // `name`: a file path, or "@name" for the abstract namespace.
  explicit NotifySocket(std::string name) : name_(std::move(name)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd_ >= 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, name_.data(), name_.size());
    socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name_.size());
    if (name_[0] == '@')
      address.sun_path[0] = '\0';
    else
      ++length;
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&address), length) == 0);
  }
  ~NotifySocket() { ::close(fd_); }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  // The next datagram, or nullopt if none arrives within `timeout`.
  std::optional<std::string> receive(std::chrono::milliseconds timeout) {
    timeval tv{static_cast<time_t>(timeout.count() / 1000), static_cast<suseconds_t>(timeout.count() % 1000 * 1000)};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<std::size_t>(n));
  }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  int fd_ = -1;
};

std::string abstractName() {
  std::random_device rd;
  return "@tslam-test-notify-" + std::to_string(rd());
}

// A GPIO output line that records what it was set to and when.
struct RecordingLine final : hal::devices::GpioOutputLine {
  std::vector<std::pair<std::chrono::steady_clock::time_point, bool>> writes;
  void set(bool on) override { writes.emplace_back(std::chrono::steady_clock::now(), on); }
};

struct RecordingChip final : hal::devices::GpioChip {
  std::vector<std::unique_ptr<RecordingLine>>* lines;
  explicit RecordingChip(std::vector<std::unique_ptr<RecordingLine>>* l) : lines(l) {}
  std::string name() const override { return "mock"; }
  std::unique_ptr<hal::devices::GpioInputLine> requestInput(unsigned, hal::devices::EdgeRequest,
                                                            const std::string&) override {
    throw hal::DeviceError("mock: no inputs");
  }
  std::unique_ptr<hal::devices::GpioOutputLine> requestOutput(unsigned, bool initial, const std::string&) override {
    auto line = std::make_unique<ForwardingLine>(*this);
    line->set(initial);
    return line;
  }
  // Each requested output records into a line kept by the test.
  struct ForwardingLine final : hal::devices::GpioOutputLine {
    RecordingLine* target;
    explicit ForwardingLine(RecordingChip& chip) {
      chip.lines->push_back(std::make_unique<RecordingLine>());
      target = chip.lines->back().get();
    }
    void set(bool on) override { target->set(on); }
  };
};

hal::EncoderTicks ticks(double t) {
  hal::EncoderTicks m;
  m.stamp = hal::timeFromSeconds(t);
  return m;
}
hal::ImuSample imu(double t) {
  hal::ImuSample m;
  m.stamp = hal::timeFromSeconds(t);
  return m;
}
hal::LidarScan scan(double t) {
  hal::LidarScan m;
  m.stamp = hal::timeFromSeconds(t);
  return m;
}

using Encoders = hal::ScriptedDevice<hal::EncoderTicks>;
using Imu = hal::ScriptedDevice<hal::ImuSample>;
using Lidar = hal::ScriptedDevice<hal::LidarScan>;

std::unique_ptr<Encoders> goodEncoders() {
  auto d = std::make_unique<Encoders>("wheel encoders", 1s);
  for (int i = 0; i < 5; ++i) d->data(ticks(0.01 * i));
  return d;
}
std::unique_ptr<Imu> goodImu() {
  auto d = std::make_unique<Imu>("xsens", 1s);
  for (int i = 0; i < 5; ++i) d->data(imu(0.01 * i));
  return d;
}
std::unique_ptr<Lidar> goodLidar() {
  auto d = std::make_unique<Lidar>("vlp16", 1s);
  for (int i = 0; i < 3; ++i) d->data(scan(0.1 * i));
  return d;
}

hal::devices::DeviceSource sourceOf(std::unique_ptr<Encoders> e, std::unique_ptr<Imu> i, std::unique_ptr<Lidar> l) {
  std::vector<std::unique_ptr<hal::devices::DeviceStream>> streams;
  streams.push_back(hal::devices::asStream<hal::EncoderTicks>("encoders", std::move(e)));
  streams.push_back(hal::devices::asStream<hal::ImuSample>("imu", std::move(i)));
  streams.push_back(hal::devices::asStream<hal::LidarScan>("lidar", std::move(l)));
  hal::devices::DeviceSourceConfig config;
  config.reopen_interval = 20ms;
  config.read_timeout = 10ms;
  return hal::devices::DeviceSource(std::move(streams), config);
}

const CheckResult& checkNamed(const std::vector<CheckResult>& checks, const std::string& name) {
  for (const auto& c : checks)
    if (c.name == name) return c;
  FAIL("no check named " << name);
  throw std::logic_error("unreachable");
}

Config configIn(const tslam::test::TempDir& dir) {
  Config config;
  config.run.out_dir = (dir / "run").string();
  config.service.min_free_disk_mb = 1.0;
  return config;
}

}  // namespace

TEST_CASE("sd_notify: each state is one datagram on the notify socket, by path and in the abstract namespace") {
  tslam::test::TempDir dir;
  for (const std::string& name : {(dir / "notify").string(), abstractName()}) {
    INFO(name);
    NotifySocket socket(name);
    SdNotifier notifier(name);
    REQUIRE(notifier.enabled());
    REQUIRE(notifier.ready("surveying"));
    CHECK(socket.receive(1s) == std::optional<std::string>("READY=1\nSTATUS=surveying"));
    REQUIRE(notifier.watchdog());
    CHECK(socket.receive(1s) == std::optional<std::string>("WATCHDOG=1"));
    REQUIRE(notifier.stopping("bye"));
    CHECK(socket.receive(1s) == std::optional<std::string>("STOPPING=1\nSTATUS=bye"));
  }
}

TEST_CASE("sd_notify: without NOTIFY_SOCKET nothing is sent, a socket nobody listens on is an error, not a crash") {
  SdNotifier disabled;
  CHECK_FALSE(disabled.enabled());
  CHECK(disabled.watchdog());
  tslam::test::TempDir dir;
  SdNotifier nobody((dir / "absent").string());
  CHECK_FALSE(nobody.watchdog());
  CHECK_THAT(nobody.lastError(), Catch::Contains("absent"));
  SdNotifier relative("relative/path");
  CHECK_FALSE(relative.watchdog());
  CHECK_THAT(relative.lastError(), Catch::Contains("relative/path"));
}

TEST_CASE("sd_notify: a notify socket nobody reads drops the message instead of blocking the sender") {
  // The kernel queues net.unix.max_dgram_qlen datagrams (10 by default);
  // past that a blocking send would wait for the reader forever.
  const std::string name = abstractName();
  NotifySocket socket(name);
  SdNotifier notifier(name);
  int sent = 0;
  for (int i = 0; i < 2000 && notifier.watchdog(); ++i) ++sent;
  CHECK(sent < 2000);
  CHECK_THAT(notifier.lastError(), Catch::Contains("queue is full"));
  CHECK(socket.receive(1s) == std::optional<std::string>("WATCHDOG=1"));  // what was queued arrives
}

TEST_CASE("watchdog period: WATCHDOG_USEC for this process only") {
  ::setenv("WATCHDOG_USEC", "30000000", 1);
  ::unsetenv("WATCHDOG_PID");
  CHECK(watchdogPeriodFromEnvironment() == std::optional(std::chrono::microseconds(30000000)));
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  CHECK(watchdogPeriodFromEnvironment() == std::optional(std::chrono::microseconds(30000000)));
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
  CHECK_FALSE(watchdogPeriodFromEnvironment());
  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "soon", 1);
  CHECK_FALSE(watchdogPeriodFromEnvironment());
  ::unsetenv("WATCHDOG_USEC");
  CHECK_FALSE(watchdogPeriodFromEnvironment());
}

TEST_CASE("watchdog: pings while the pipeline beats, none once it hangs") {
  const std::string name = abstractName();
  NotifySocket socket(name);
  WatchdogPinger pinger(SdNotifier(name), 40ms);  // pings every 20 ms at most
  // No progress yet: no ping.
  CHECK_FALSE(socket.receive(100ms));
  // Progress: pings arrive.
  for (int i = 0; i < 10; ++i) {
    pinger.beat();
    std::this_thread::sleep_for(10ms);
  }
  CHECK(socket.receive(200ms) == std::optional<std::string>("WATCHDOG=1"));
  // Hung: after the ping for the last beat, silence.
  std::this_thread::sleep_for(50ms);
  while (socket.receive(10ms)) {
  }
  const auto pings = pinger.pings();
  CHECK_FALSE(socket.receive(200ms));
  CHECK(pinger.pings() == pings);
  // Progress again: pings again.
  pinger.beat();
  CHECK(socket.receive(200ms) == std::optional<std::string>("WATCHDOG=1"));
}

TEST_CASE("self-test: every configured device delivering passes") {
  tslam::test::TempDir dir;
  auto source = sourceOf(goodEncoders(), goodImu(), goodLidar());
  const SelfTestReport report = runSelfTest(configIn(dir), &source);
  INFO(formatSelfTest(report));
  CHECK(report.ok());
  CHECK(report.checks.size() == 6);  // config, disk, clock, 3 devices
  CHECK(checkNamed(report.checks, "lidar").ok);
  CHECK_THAT(formatSelfTest(report), Catch::StartsWith("self-test passed"));
}

TEST_CASE("self-test: a device that cannot be opened fails with its blink code and the reason") {
  tslam::test::TempDir dir;
  auto imu = goodImu();
  imu->failOpenWith("/dev/ttyUSB0: no such file");
  auto source = sourceOf(goodEncoders(), std::move(imu), goodLidar());
  Config config = configIn(dir);
  config.service.device_timeout_s = 0.3;
  const SelfTestReport report = runSelfTest(config, &source);
  INFO(formatSelfTest(report));
  REQUIRE(report.firstFailure());
  CHECK(report.firstFailure()->name == "imu");
  CHECK(report.firstFailure()->blink_code == 5);
  CHECK_THAT(report.firstFailure()->detail, Catch::Contains("ttyUSB0: no such file"));
  CHECK(checkNamed(report.checks, "encoders").ok);
  CHECK(checkNamed(report.checks, "lidar").ok);
}

TEST_CASE("self-test: a silent device fails (present but no data within the timeout)") {
  tslam::test::TempDir dir;
  auto lidar = std::make_unique<Lidar>("vlp16", 1s);
  lidar->silence(10s);
  auto source = sourceOf(goodEncoders(), goodImu(), std::move(lidar));
  Config config = configIn(dir);
  config.service.device_timeout_s = 0.3;
  const SelfTestReport report = runSelfTest(config, &source);
  INFO(formatSelfTest(report));
  REQUIRE(report.firstFailure());
  CHECK(report.firstFailure()->name == "lidar");
  CHECK(report.firstFailure()->blink_code == 6);
  CHECK_THAT(report.firstFailure()->detail, Catch::Contains("no data within 300 ms"));
  CHECK_THAT(report.firstFailure()->detail, Catch::Contains("0 messages"));
}

TEST_CASE("self-test: a device that disconnects after its first data fails") {
  tslam::test::TempDir dir;
  auto encoders = std::make_unique<Encoders>("wheel encoders", 1s);
  encoders->data(ticks(0.0)).disconnect("CAN bus-off");
  auto source = sourceOf(std::move(encoders), goodImu(), goodLidar());
  Config config = configIn(dir);
  config.service.device_timeout_s = 0.3;
  const SelfTestReport report = runSelfTest(config, &source);
  INFO(formatSelfTest(report));
  REQUIRE(report.firstFailure());
  CHECK(report.firstFailure()->name == "encoders");
  CHECK(report.firstFailure()->blink_code == 4);
  CHECK_THAT(report.firstFailure()->detail, Catch::Contains("CAN bus-off"));
}

TEST_CASE("self-test: the camera and the radiation probe fail with their own codes (7, 8)") {
  // The stream names are the ones hal/src/devices/backends.cpp gives them.
  tslam::test::TempDir dir;
  Config config = configIn(dir);
  config.service.device_timeout_s = 0.3;
  auto camera = std::make_unique<hal::ScriptedDevice<hal::RgbdFrame>>("realsense", 1s);
  camera->failOpenWith("no RealSense on the USB bus");
  auto probe = std::make_unique<hal::ScriptedDevice<hal::RadiationReading>>("probe", 1s);
  probe->silence(10s);
  std::vector<std::unique_ptr<hal::devices::DeviceStream>> streams;
  streams.push_back(hal::devices::asStream<hal::RgbdFrame>("camera", std::move(camera)));
  streams.push_back(hal::devices::asStream<hal::RadiationReading>("radiation", std::move(probe)));
  hal::devices::DeviceSourceConfig source_config;
  source_config.reopen_interval = 20ms;
  source_config.read_timeout = 10ms;
  hal::devices::DeviceSource source(std::move(streams), source_config);
  const SelfTestReport report = runSelfTest(config, &source);
  INFO(formatSelfTest(report));
  const CheckResult& camera_check = checkNamed(report.checks, "camera");
  CHECK_FALSE(camera_check.ok);
  CHECK(camera_check.blink_code == 7);
  CHECK_THAT(camera_check.detail, Catch::Contains("no RealSense on the USB bus"));
  const CheckResult& probe_check = checkNamed(report.checks, "radiation");
  CHECK_FALSE(probe_check.ok);
  CHECK(probe_check.blink_code == 8);
  CHECK_THAT(probe_check.detail, Catch::Contains("no data within 300 ms"));
  REQUIRE(report.firstFailure());
  CHECK(report.firstFailure()->blink_code == 7);  // the first failing check in stream order
}

TEST_CASE("self-test: config, disk and clock checks fail with their codes") {
  tslam::test::TempDir dir;
  Config config = configIn(dir);
  CHECK(checkConfig(config).ok);
  config.service.clock_not_before = "13/12/2026";
  CHECK_FALSE(checkConfig(config).ok);
  CHECK(checkConfig(config).blink_code == 1);
  CHECK_THAT(checkConfig(config).detail, Catch::Contains("service.clock_not_before"));
  tslam::test::writeFile(dir / "file", "x");
  config = configIn(dir);
  config.run.out_dir = (dir / "file" / "run").string();  // below a regular file: cannot be created
  CHECK_FALSE(checkConfig(config).ok);
  CHECK_THAT(checkConfig(config).detail, Catch::Contains("run.out_dir"));

  CHECK(checkDiskSpace(dir / "not" / "yet", 1.0).ok);  // the nearest existing parent counts
  const CheckResult full = checkDiskSpace(dir.path(), 1e12);
  CHECK_FALSE(full.ok);
  CHECK(full.blink_code == 2);
  CHECK_THAT(full.detail, Catch::Contains("MB free"));

  const auto date = [](int y, int m, int d) {
    std::tm t{};
    t.tm_year = y - 1900;
    t.tm_mon = m - 1;
    t.tm_mday = d;
    return std::chrono::system_clock::from_time_t(::timegm(&t));
  };
  CHECK(checkClock(date(2026, 12, 13), "2026-01-01").ok);
  CHECK(checkClock(date(2026, 1, 1), "2026-01-01").ok);
  const CheckResult unset = checkClock(date(1970, 1, 1) + 42s, "2026-01-01");
  CHECK_FALSE(unset.ok);
  CHECK(unset.blink_code == 3);
  CHECK_THAT(unset.detail, Catch::Contains("1970-01-01T00:00:42Z"));
}

TEST_CASE("self-test outcome on the status LED: a failure blinks its code, a pass lights it") {
  std::vector<std::unique_ptr<RecordingLine>> lines;
  tslam::test::TempDir dir;
  Config config = configIn(dir);
  config.service.device_timeout_s = 0.2;
  config.service.failure_blink_s = 1.2;  // one repetition of code 5 is 4 s: see two flashes in 1.2 s
  auto imu = goodImu();
  imu->failOpenWith("unplugged");
  auto source = sourceOf(goodEncoders(), std::move(imu), goodLidar());
  OnboardService onboard(config.service, SdNotifier(), std::make_unique<RecordingChip>(&lines), std::nullopt);
  std::ostringstream out;
  const auto report = onboard.selfTest(config, &source, out);
  CHECK_FALSE(report.ok());
  CHECK_THAT(out.str(), Catch::Contains("blink code 5"));
  CHECK(tslam::test::readFile(std::filesystem::path(config.run.out_dir) / "self_test.json").find("\"blink_code\": 5") !=
        std::string::npos);
  REQUIRE(lines.size() == 1);
  int flashes = 0;
  for (const auto& [when, on] : lines[0]->writes) flashes += on ? 1 : 0;
  CHECK(flashes == 3);                          // 0.0, 0.5, 1.0 s: flashes of code 5 so far
  CHECK_FALSE(lines[0]->writes.back().second);  // dark when the process goes on to exit
}

TEST_CASE("blink codes: N flashes then a pause, code 0 steady on") {
  for (int code = 1; code <= 9; ++code) {
    INFO(code);
    int rising = 0;
    bool previous = false;
    for (double t = 0; t < blinkCodePeriod(code); t += 0.01) {
      const bool lit = blinkCodeLit(code, t);
      rising += lit && !previous;
      previous = lit;
    }
    CHECK(rising == code);
    CHECK_FALSE(blinkCodeLit(code, blinkCodePeriod(code) - 0.01));  // the pause
    CHECK(blinkCodeLit(code, blinkCodePeriod(code) + 0.01));        // repeats
  }
  CHECK(blinkCodeLit(0, 123.4));
  CHECK(blinkCodeOf("config") == 1);
  CHECK(blinkCodeOf("radiation") == 8);
  CHECK(blinkCodeOf("something else") == 9);
}

TEST_CASE("checkpoint: written and read back exactly, malformed files are named errors") {
  tslam::test::TempDir dir;
  Checkpoint c;
  c.segment = 2;
  c.stamp = hal::timeFromNanoseconds(123456789012);
  c.T_world_robot.translate(Eigen::Vector3d(100.25, -3.5, 0.125));
  c.T_world_robot.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  c.keyframes = 77;
  c.distance_m = 512.5;
  c.last_door = "door-3";
  c.odometry_scale = {1204.75, 1200.0};
  writeCheckpoint(checkpointPath(dir.path()), c);
  const auto back = readCheckpoint(checkpointPath(dir.path()));
  REQUIRE(back);
  CHECK(back->segment == 2);
  CHECK(back->stamp == c.stamp);
  CHECK(back->T_world_robot.isApprox(c.T_world_robot, 1e-12));
  CHECK(back->keyframes == 77);
  CHECK(back->last_door == "door-3");
  CHECK(back->odometry_scale.graph_m == 1204.75);
  CHECK(back->odometry_scale.odometry_m == 1200.0);
  CHECK_FALSE(back->complete);
  CHECK_FALSE(std::filesystem::exists(dir / "resume.json.tmp"));

  CHECK_FALSE(readCheckpoint(dir / "absent.json"));
  tslam::test::writeFile(dir / "bad.json", "{\"segment\": 1}");
  CHECK_THROWS_WITH(readCheckpoint(dir / "bad.json"), Catch::Contains("bad.json") && Catch::Contains("stamp_ns"));
  tslam::test::writeFile(
      dir / "negative.json",
      "{\"segment\": 1, \"stamp_ns\": 5, \"T_world_robot\": {\"x\": 0, \"y\": 0, \"z\": 0, \"qw\": 1, "
      "\"qx\": 0, \"qy\": 0, \"qz\": 0}, \"keyframes\": 1, \"distance_m\": 1, \"last_door\": \"\", "
      "\"complete\": false, \"odometry_scale\": {\"graph_m\": -1, \"odometry_m\": 1}}");
  CHECK_THROWS_WITH(readCheckpoint(dir / "negative.json"),
                    Catch::Contains("negative.json") && Catch::Contains("odometry_scale"));
  tslam::test::writeFile(dir / "cut.json", "{\"segment\": 1, \"stamp");
  CHECK_THROWS_WITH(readCheckpoint(dir / "cut.json"), Catch::Contains("not JSON"));
}

TEST_CASE("resume: the interrupted segment moves aside and the survey trajectory joins the segments") {
  tslam::test::TempDir dir;
  using eval::StampedPose;
  const auto pose = [](double t, double x) {
    StampedPose p;
    p.stamp = hal::timeFromSeconds(t);
    p.T_world_robot.translation().x() = x;
    return p;
  };
  // Segment 0 ran to t = 3 s; its checkpoint is at t = 2 s (the crash came later).
  eval::writeTumTrajectory(dir / "trajectory_ggo.tum", {pose(1, 1), pose(2, 2), pose(3, 3)});
  Checkpoint c;
  c.stamp = hal::timeFromSeconds(2);
  writeCheckpoint(checkpointPath(dir.path()), c);
  const auto resumed = prepareResume(dir.path());
  REQUIRE(resumed);
  CHECK(resumed->stamp == c.stamp);
  CHECK(std::filesystem::exists(dir / "segments" / "0" / "trajectory_ggo.tum"));
  CHECK_FALSE(std::filesystem::exists(dir / "trajectory_ggo.tum"));
  CHECK_FALSE(std::filesystem::exists(dir / "resume.json"));
  // Segment 1 continues after the checkpoint.
  eval::writeTumTrajectory(dir / "trajectory_ggo.tum", {pose(2.5, 2.4), pose(4, 4)});
  writeSurveyTrajectory(dir.path());
  const auto survey = eval::readTumTrajectory(dir / "trajectory_ggo_survey.tum");
  REQUIRE(survey.size() == 4);
  CHECK(survey[1].T_world_robot.translation().x() == 2);
  CHECK(survey[2].T_world_robot.translation().x() == Approx(2.4));

  // A completed survey is not resumed.
  c.complete = true;
  writeCheckpoint(checkpointPath(dir.path()), c);
  CHECK_FALSE(prepareResume(dir.path()));
}
