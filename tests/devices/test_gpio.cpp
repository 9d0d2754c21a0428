// GPIO logic against a mock chip (no GPIO hardware here): the simulator's
// radiation pulses counted into dose rates, the marker button debounced,
// the status LED's patterns; the libgpiod class is opened for real.
#include <catch2/catch.hpp>
#include <deque>
#include <map>

#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/devices/gpio.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

// A chip whose lines replay queued edges on a simulated clock: waiting
// advances the clock to the next edge (or by the timeout).
class MockChip final : public GpioChip {
 public:
  struct Line {
    std::deque<GpioWait> edges;
    std::vector<std::pair<Time, bool>> writes;
    bool fail = false;
  };
  Time now{};
  std::map<unsigned, Line> lines;

  std::string name() const override { return "mockchip"; }
  std::unique_ptr<GpioInputLine> requestInput(unsigned line, EdgeRequest, const std::string&) override {
    if (!lines.count(line)) throw DeviceError("mockchip line " + std::to_string(line) + ": no such line");
    return std::make_unique<Input>(*this, lines[line]);
  }
  std::unique_ptr<GpioOutputLine> requestOutput(unsigned line, bool initial, const std::string&) override {
    lines[line].writes.push_back({now, initial});
    return std::make_unique<Output>(*this, lines[line]);
  }

 private:
  struct Input final : GpioInputLine {
    Input(MockChip& c, Line& l) : chip(c), line(l) {}
    GpioWait waitEdge(Duration timeout) override {
      if (line.fail) return {GpioWait::Status::error, {}, Edge::rising, "mockchip: line gone"};
      if (!line.edges.empty() && line.edges.front().stamp <= chip.now + timeout) {
        GpioWait e = line.edges.front();
        line.edges.pop_front();
        chip.now = std::max(chip.now, e.stamp);
        return e;
      }
      chip.now += timeout;
      return {};
    }
    MockChip& chip;
    Line& line;
  };
  struct Output final : GpioOutputLine {
    Output(MockChip& c, Line& l) : chip(c), line(l) {}
    void set(bool on) override { line.writes.push_back({chip.now, on}); }
    MockChip& chip;
    Line& line;
  };
};

GpioWait edgeAt(double t, Edge e) { return {GpioWait::Status::edge, timeFromSeconds(t), e, ""}; }

}  // namespace

TEST_CASE("radiation pulses from the simulator counted per interval into the configured dose rate") {
  sim::SimConfig c = tslam::test::smallSim(30.0, false, false, false);
  c.radiation.enabled = true;
  c.radiation.gpio_pulses = true;
  c.radiation.background_uSv_h = 0.5;
  sim::Simulator sim(c);
  MockChip chip;
  std::vector<RadiationReading> truth;
  std::map<std::int64_t, std::uint32_t> rising_per_second;
  while (auto m = sim.next()) {
    if (auto* r = std::get_if<RadiationReading>(&*m)) truth.push_back(*r);
    if (auto* e = std::get_if<GpioEdgeEvent>(&*m)) {
      chip.lines[17].edges.push_back({GpioWait::Status::edge, e->stamp, e->edge, ""});
      if (e->edge == Edge::rising) ++rising_per_second[toNanoseconds(e->stamp) / 1'000'000'000];
    }
  }
  REQUIRE(truth.size() == 30);

  PulseCounterConfig config;
  config.line = 17;
  config.uSv_h_per_cps = 1.0 / c.radiation.sensitivity_cps_per_uSv_h;
  RadiationPulseCounter probe(chip, config, [&] { return chip.now; });
  probe.open();
  std::vector<RadiationReading> got;
  while (got.size() < truth.size()) {
    auto r = probe.read(milliseconds(400));
    if (r.status == ReadStatus::message) got.push_back(*r.message);
    REQUIRE(r.status != ReadStatus::disconnected);
  }
  double sum_truth = 0, sum_got = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    CHECK(got[i].stamp == truth[i].stamp);
    CHECK(got[i].counts == rising_per_second[static_cast<std::int64_t>(i)]);  // every pulse on the line, once
    CHECK(got[i].dose_rate_uSv_h == Approx(got[i].counts / c.radiation.sensitivity_cps_per_uSv_h));
    sum_truth += truth[i].dose_rate_uSv_h;
    sum_got += got[i].dose_rate_uSv_h;
  }
  // The line loses only pulses merged by the 10 us pulse width.
  CHECK(sum_got <= sum_truth);
  CHECK(sum_got == Approx(sum_truth).epsilon(0.02));
  CHECK(sum_got / 30 > 0.3);

  chip.lines[17].fail = true;
  auto lost = probe.read(milliseconds(100));
  CHECK(lost.status == ReadStatus::disconnected);
  CHECK(probe.health().state == HealthState::disconnected);
  CHECK_THAT(probe.health().reason, Contains("line gone"));
  CHECK_THROWS_WITH(RadiationPulseCounter(chip, {17, 0.0, 0.01, {}}), Contains("positive"));
}

TEST_CASE("marker button: bounces ignored, one event per press, active-low wiring") {
  MockChip chip;
  auto& edges = chip.lines[27].edges;
  // Press at 1.0 s with contact bounce, release at 1.3 s; press at 2.0 s.
  for (double t : {1.0, 1.002, 1.004, 1.006})
    edges.push_back(edgeAt(t, t == 1.002 || t == 1.006 ? Edge::rising : Edge::falling));
  edges.push_back(edgeAt(1.3, Edge::rising));
  edges.push_back(edgeAt(2.0, Edge::falling));
  MarkerButton button(chip, {27, true, milliseconds(30)});
  button.open();
  std::vector<GpioEdgeEvent> presses;
  for (int i = 0; i < 5; ++i)
    if (auto r = button.read(milliseconds(500)); r.status == ReadStatus::message) presses.push_back(*r.message);
  REQUIRE(presses.size() == 2);
  CHECK(presses[0].stamp == timeFromSeconds(1.0));
  CHECK(presses[1].stamp == timeFromSeconds(2.0));
  CHECK(presses[0].line == 27);
  CHECK(button.health().garbage == 3);
  MarkerButton absent(chip, {5, true, milliseconds(30)});
  CHECK_THROWS_WITH(absent.open(), Contains("line 5"));
}

TEST_CASE("status LED: steady when ok, slow blink when stale, fast blink when disconnected") {
  MockChip chip;
  StatusLed led(chip, 22);
  auto toggles = [&](HealthState state, double from) {
    const std::size_t before = chip.lines[22].writes.size();
    for (int i = 0; i < 100; ++i) led.show(state, timeFromSeconds(from + i * 0.01));  // 1 s at 100 Hz
    return chip.lines[22].writes.size() - before;
  };
  CHECK(toggles(HealthState::ok, 0.0) == 0);
  CHECK(toggles(HealthState::stale, 10.0) == 1);  // on (already) until 10.5 s, then off
  CHECK(toggles(HealthState::disconnected, 20.0) == 8);
  CHECK(chip.lines[22].writes.front().second == true);
}

TEST_CASE("libgpiod chip: a missing chip is a clear error, bad lines on a real chip too") {
  if (!haveLibgpiod()) {
    CHECK_THROWS_WITH(openGpiodChip("gpiochip0"), Contains("without libgpiod"));
    TSLAM_SKIP("built without libgpiod: only the error path is checked");
  }
  CHECK_THROWS_WITH(openGpiodChip("/nonexistent/gpiochip9"), Contains("gpiochip9") && Contains("cannot open"));
  try {
    auto chip = openGpiodChip("gpiochip0");
    CHECK_THROWS_WITH(chip->requestInput(100000, EdgeRequest::rising, "tunnelslam-test"), Contains("line 100000"));
  } catch (const DeviceError& e) {
    TSLAM_SKIP(std::string("no GPIO chip on this machine (") + e.what() + "): the mock chip tests cover the logic");
  }
}
