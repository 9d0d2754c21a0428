// The simulator's sensors: noise statistics against the configuration,
// packet consistency, time order and determinism.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <numeric>

#include "sim_test_config.hpp"
#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/sim/simulator.hpp"

using namespace tslam::hal;
using namespace tslam::hal::sim;

namespace {

SimConfig only(const char* stream, SimConfig c = tslam::test::smallRing()) {
  c.lidar.enabled = std::string(stream) == "lidar";
  c.camera.enabled = std::string(stream) == "camera";
  c.encoders.enabled = std::string(stream) == "encoders";
  c.imu.enabled = std::string(stream) == "imu";
  c.radiation.enabled = std::string(stream) == "radiation";
  return c;
}

template <class T>
std::vector<T> collect(Simulator& sim) {
  std::vector<T> out;
  while (auto m = sim.next())
    if (auto* v = std::get_if<T>(&*m)) out.push_back(*v);
  return out;
}

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

}  // namespace

TEST_CASE("LIDAR range noise and dropouts follow the configuration", "[sim][lidar]") {
  SimConfig c = only("lidar");
  c.lidar.dropout_probability = 0.05;
  const Simulator sim(c);
  std::vector<LidarFiring> firings;
  for (std::uint64_t n = 0; n < 1800; ++n) sim.castFiringSequence(n, firings);  // one rotation
  std::vector<double> errors;
  int eligible = 0, dropped = 0;
  for (const LidarFiring& f : firings) {
    if (f.true_range_m <= 0) continue;
    if (f.range_m > 0) errors.push_back(f.range_m - f.true_range_m);
    if (f.true_range_m > 1 && f.true_range_m < 30) {
      ++eligible;
      dropped += f.range_m == 0 ? 1 : 0;
    }
  }
  REQUIRE(errors.size() > 20000);
  const Stats e = stats(errors);
  CHECK(std::abs(e.mean) < 4 * c.lidar.range_noise_m / std::sqrt(errors.size()));
  CHECK(e.sd == Approx(c.lidar.range_noise_m).epsilon(0.03));
  // Random dropouts plus the grazing ones: at least the configured rate, not wildly more.
  const double rate = static_cast<double>(dropped) / eligible;
  CHECK(rate > 0.045);
  CHECK(rate < 0.25);
}

TEST_CASE("decoded VLP-16 packets give back the simulated points within quantisation", "[sim][lidar]") {
  SimConfig c = only("lidar");
  c.lidar.output = "both";
  c.duration_s = 0.35;
  Simulator sim(c);
  std::vector<LidarPacket> packets;
  std::vector<LidarScan> scans;
  std::optional<Time> last;
  while (auto m = sim.next()) {
    if (last) REQUIRE(stampOf(*m) >= *last);
    last = stampOf(*m);
    if (auto* p = std::get_if<LidarPacket>(&*m)) packets.push_back(*p);
    if (auto* s = std::get_if<LidarScan>(&*m)) scans.push_back(*s);
  }
  REQUIRE(scans.size() == 3);
  CHECK(packets.size() == Approx(0.35 / (24 * 55.296e-6)).margin(2));
  for (const LidarScan& s : scans) CHECK(s.points.size() > 20000);
  const Eigen::Isometry3d T_robot_lidar = sim.T_robot_lidar();
  (void)T_robot_lidar;
  for (std::size_t p : {std::size_t{0}, std::size_t{17}, packets.size() - 1}) {
    REQUIRE(packets[p].bytes.size() == 1206);
    const auto fields = codec::vlp16::decodePacket(packets[p].bytes);
    REQUIRE(fields.ok());
    for (std::size_t seq = 0; seq < 24; ++seq) {
      std::vector<LidarFiring> truth;
      sim.castFiringSequence(p * 24 + seq, truth);
      for (std::size_t l = 0; l < 16; ++l) {
        const LidarFiring& f = truth[l];
        const auto& raw = fields->returns[seq][l];
        if (f.range_m == 0) {
          CHECK(raw.distance_2mm == 0);
          continue;
        }
        const LidarPoint got = codec::vlp16::toPoint(raw.distance_2mm, raw.reflectivity, l,
                                                     codec::vlp16::firingAzimuthDeg(*fields, seq, l));
        const LidarPoint want = codec::vlp16::toPoint(0, 0, l, 0);
        (void)want;
        const double w = codec::vlp16::laserElevationDeg(l) * M_PI / 180, a = f.azimuth_deg * M_PI / 180;
        const Eigen::Vector3d exact(f.range_m * std::cos(w) * std::sin(a), f.range_m * std::cos(w) * std::cos(a),
                                    f.range_m * std::sin(w));
        // 1 mm of range rounding and 0.01 deg of azimuth quantisation.
        CHECK((Eigen::Vector3d(got.x, got.y, got.z) - exact).norm() < 1.1e-3 + f.range_m * 0.011 * M_PI / 180);
      }
    }
  }
}

TEST_CASE("encoder ticks measure the distance travelled within the scale error", "[sim][encoders]") {
  for (const char* kind : {"differential", "mecanum"}) {
    SimConfig c = only("encoders");
    c.platform.kind = kind;
    c.encoders.slip_episodes_per_km = 0;
    c.duration_s = 40;
    c.trajectory.stop_interval_s = 0;
    Simulator sim(c);
    const auto ticks = collect<EncoderTicks>(sim);
    REQUIRE(ticks.size() == static_cast<std::size_t>(c.duration_s * c.encoders.rate_hz) + 1);
    const std::size_t wheels = std::string(kind) == "mecanum" ? 4 : 2;
    CHECK(ticks.back().wheel_count == wheels);
    const double distance = sim.trajectory().routeDistance(ticks.back().stamp) - sim.trajectory().routeDistance(Time{});
    const double per_tick = 2 * M_PI * c.platform.wheel_radius_m / c.encoders.ticks_per_revolution;
    double mean_ticks = 0;
    for (std::size_t w = 0; w < wheels; ++w) mean_ticks += static_cast<double>(ticks.back().position_ticks[w]);
    mean_ticks /= static_cast<double>(wheels);
    CHECK(mean_ticks * per_tick == Approx(distance).epsilon(4 * c.encoders.scale_error_sigma + 0.01));
    CHECK(mean_ticks * per_tick != Approx(distance).epsilon(1e-5));  // the scale error is there
  }
}

TEST_CASE("IMU: gravity, turn rate and white noise as configured", "[sim][imu]") {
  SimConfig c = only("imu");
  c.duration_s = 20;
  c.ring.floor_height_amplitude_m = 0;
  c.trajectory.stop_interval_s = 0;
  c.imu.gyro_bias_random_walk = 0;
  c.imu.accel_bias_random_walk = 0;
  c.trajectory.lateral_wander_m = 0;
  Simulator sim(c);
  const auto samples = collect<ImuSample>(sim);
  REQUIRE(samples.size() == 4001);
  std::vector<double> gz, az;
  for (const ImuSample& s : samples)
    if (toSeconds(s.stamp) > 5) {                  // cruising
      gz.push_back(s.angular_velocity_rad_s.x());  // roll rate: zero on a level floor
      az.push_back(s.linear_acceleration_m_s2.z());
    }
  const double sigma_gyro = c.imu.gyro_noise_density * std::sqrt(c.imu.rate_hz);
  const double sigma_accel = c.imu.accel_noise_density * std::sqrt(c.imu.rate_hz);
  CHECK(stats(gz).sd == Approx(sigma_gyro).epsilon(0.1));
  CHECK(stats(az).sd == Approx(sigma_accel).epsilon(0.1));
  CHECK(stats(az).mean == Approx(c.imu.gravity_m_s2).margin(5 * c.imu.accel_initial_bias_sigma));
  // Noise-free, the gyro's mean over a lap section is the ring's turn rate plus wander.
  c.imu.gyro_noise_density = c.imu.accel_noise_density = 0;
  c.imu.gyro_initial_bias_sigma = c.imu.accel_initial_bias_sigma = 0;
  Simulator clean(c);
  const auto exact = collect<ImuSample>(clean);
  const double yaw0 = std::atan2(clean.T_world_robot(exact[1000].stamp).linear()(1, 0),
                                 clean.T_world_robot(exact[1000].stamp).linear()(0, 0));
  const double yaw1 = std::atan2(clean.T_world_robot(exact[3000].stamp).linear()(1, 0),
                                 clean.T_world_robot(exact[3000].stamp).linear()(0, 0));
  double integrated = 0;
  for (std::size_t i = 1000; i < 3000; ++i) integrated += exact[i].angular_velocity_rad_s.z() / c.imu.rate_hz;
  CHECK(integrated == Approx(std::remainder(yaw1 - yaw0, 2 * M_PI)).margin(2e-3));
}

TEST_CASE("radiation probe counts are Poisson with the field's mean, GPIO pulses match", "[sim][radiation]") {
  SimConfig c = only("radiation");
  c.radiation.source_count = 0;
  c.radiation.gpio_pulses = true;
  c.duration_s = 300;
  Simulator sim(c);
  std::vector<double> counts;
  std::uint64_t rising = 0, total = 0;
  while (auto m = sim.next()) {
    if (auto* r = std::get_if<RadiationReading>(&*m)) {
      counts.push_back(r->counts);
      total += r->counts;
      CHECK(r->dose_rate_uSv_h == Approx(r->counts / c.radiation.sensitivity_cps_per_uSv_h));
    }
    if (auto* e = std::get_if<GpioEdgeEvent>(&*m)) rising += e->edge == Edge::rising ? 1 : 0;
  }
  REQUIRE(counts.size() == 300);
  const double mean = c.radiation.background_uSv_h * c.radiation.sensitivity_cps_per_uSv_h;
  const Stats s = stats(counts);
  CHECK(s.mean == Approx(mean).margin(4 * std::sqrt(mean / counts.size())));
  CHECK(s.sd * s.sd / s.mean == Approx(1.0).margin(0.3));
  CHECK(rising == total);
}

TEST_CASE("fixed monitors: the configured number are faulty, one kind in turn, the rest read the field",
          "[sim][radiation]") {
  SimConfig c = tslam::test::smallRing();
  c.ring.faulty_monitors = 5;
  c.ring.monitor_fault_kinds = "dead, stuck,drifting,miscalibrated,misplaced";
  const World w(c);
  REQUIRE(w.monitors().size() > 8);
  std::map<MonitorFault, int> kinds;
  for (const Monitor& m : w.monitors()) {
    CHECK(m.true_dose_uSv_h == Approx(w.doseRate_uSv_h(m.position_world)));
    ++kinds[m.fault];
    const double shift_m = std::abs(std::remainder(m.listed_chainage_m - m.chainage_m, w.referenceLength()));
    if (m.fault == MonitorFault::misplaced) {
      CHECK(shift_m >= c.radiation.monitor_misplacement_min_m - 0.5);
      CHECK(shift_m <= c.radiation.monitor_misplacement_max_m + 0.5);
      CHECK(w.chainage(m.listed_position_world) == Approx(m.listed_chainage_m).margin(0.05));
      CHECK(m.reading_uSv_h == Approx(m.true_dose_uSv_h).epsilon(0.15));  // it reads where it is
    } else {
      CHECK(shift_m == 0.0);
      CHECK(m.listed_position_world == m.position_world);
    }
    if (m.fault == MonitorFault::none || m.fault == MonitorFault::misplaced) {
      CHECK(m.reading_uSv_h == Approx(m.true_dose_uSv_h).epsilon(0.15));
    } else {
      CHECK(std::abs(m.reading_uSv_h - m.true_dose_uSv_h) > 0.5 * m.true_dose_uSv_h);
    }
    CHECK(w.chainage(m.position_world) == Approx(m.chainage_m).margin(0.01));
  }
  for (MonitorFault f : {MonitorFault::dead, MonitorFault::stuck, MonitorFault::drifting, MonitorFault::miscalibrated,
                         MonitorFault::misplaced})
    CHECK(kinds[f] == 1);
  c.ring.monitor_fault_kinds = "dead,leaky";
  CHECK_THROWS_WITH(World(c), Catch::Contains("monitor_fault_kinds") && Catch::Contains("'leaky'"));
}

TEST_CASE("monitor hot spots: an activated stretch at each monitor, uniform across the tunnel", "[sim][radiation]") {
  SimConfig c = tslam::test::smallRing();
  c.radiation.monitor_hot_spots = true;
  c.radiation.source_count = 0;  // only the background and the hot spots
  const World w(c);
  REQUIRE(w.hotSpots().size() == w.monitors().size());
  for (std::size_t i = 0; i < w.monitors().size(); ++i) {
    const Monitor& m = w.monitors()[i];
    const HotSpot& h = w.hotSpots()[i];
    CHECK(std::abs(h.chainage_m - m.chainage_m) <= c.radiation.hot_spot_offset_m + 1e-9);
    CHECK(h.peak_uSv_h >= c.radiation.hot_spot_min_uSv_h);
    CHECK(h.peak_uSv_h <= c.radiation.hot_spot_max_uSv_h);
    CHECK(m.true_dose_uSv_h >= 0.9 * h.peak_uSv_h);  // within +-3 m of a 12 m sigma peak: >= 97 %
    // Across the section (left and right of the axis) the hot spot's share is the same.
    const Eigen::Isometry3d T = w.T_world_reference(h.chainage_m);
    const double left = w.doseRate_uSv_h(T * Eigen::Vector3d(0, 1.5, 1));
    const double right = w.doseRate_uSv_h(T * Eigen::Vector3d(0, -1.5, 1));
    CHECK(left == Approx(right).epsilon(0.02));
  }
}

TEST_CASE("RGB-D: depth noise grows with z^2, range limits hold, texture-poor walls are plain", "[sim][camera]") {
  SimConfig c = only("camera");
  c.camera.depth_noise_coeff = 0;
  c.camera.pixel_noise = 0;
  const Simulator exact(c);
  c.camera.depth_noise_coeff = 0.004;
  const Simulator noisy(c);
  const Time t = timeFromSeconds(1.0);
  const RgbdFrame a = exact.renderCamera(t), b = noisy.renderCamera(t);
  REQUIRE(a.valid());
  std::vector<double> normalised;
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] == 0) continue;
    const double z = a.depth[i] * 0.001;
    CHECK(z >= c.camera.min_depth_m - 1e-3);
    CHECK(z <= c.camera.max_depth_m + 1e-3);
    if (z > 2 && b.depth[i] != 0) normalised.push_back((b.depth[i] - a.depth[i]) * 0.001 / (0.004 * z * z));
  }
  REQUIRE(normalised.size() > 1000);
  CHECK(stats(normalised).sd == Approx(1.0).epsilon(0.1));
  // Image gradients: a textured stretch has many, a texture-poor one few.
  auto gradientEnergy = [&](double chainage) {
    SimConfig cc = c;
    cc.trajectory.start_chainage_m = chainage;
    const RgbdFrame f = Simulator(cc).renderCamera(Time{});
    double energy = 0;
    for (int v = 0; v < f.intrinsics.height; ++v)
      for (int u = 1; u < f.intrinsics.width; ++u) {
        const std::size_t i = 3 * (static_cast<std::size_t>(v) * f.intrinsics.width + u);
        energy += std::abs(f.rgb[i] - f.rgb[i - 3]);
      }
    return energy;
  };
  const World w(c);
  for (const Stretch& s : w.stretches())
    if (s.kind == "texture_poor") CHECK(gradientEnergy(s.begin_m + 10) < 0.5 * gradientEnergy(s.begin_m - 50));
}

TEST_CASE("all streams in stamp order, same seed gives identical bytes, another seed does not", "[sim][determinism]") {
  SimConfig c = tslam::test::smallRing();
  c.duration_s = 0.6;
  c.lidar.output = "both";
  c.camera.width = 64;
  c.camera.height = 48;
  auto digest = [](SimConfig cfg) {
    Simulator sim(cfg);
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* p, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<const std::uint8_t*>(p)[i]) * 1099511628211ull;
    };
    std::optional<Time> last;
    std::size_t kinds = 0;
    std::vector<bool> seen(9, false);
    while (auto m = sim.next()) {
      if (last) REQUIRE(stampOf(*m) >= *last);
      last = stampOf(*m);
      const auto t = toNanoseconds(stampOf(*m));
      mix(&t, sizeof t);
      if (!seen[m->index()]) ++kinds;
      seen[m->index()] = true;
      std::visit(
          [&](const auto& v) {
            using V = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<V, LidarPacket>) mix(v.bytes.data(), v.bytes.size());
            if constexpr (std::is_same_v<V, LidarScan>) mix(v.points.data(), v.points.size() * sizeof(LidarPoint));
            if constexpr (std::is_same_v<V, RgbdFrame>) {
              mix(v.rgb.data(), v.rgb.size());
              mix(v.depth.data(), 2 * v.depth.size());
            }
            if constexpr (std::is_same_v<V, ImuSample>) mix(v.angular_velocity_rad_s.data(), 24);
            if constexpr (std::is_same_v<V, EncoderTicks>) mix(v.position_ticks.data(), 32);
          },
          *m);
    }
    CHECK(kinds == 5);  // encoders, imu, scans, packets, camera (no radiation reading within 0.6 s)
    return h;
  };
  const std::uint64_t first = digest(c);
  CHECK(digest(c) == first);
  c.seed = 2;
  CHECK(digest(c) != first);
}
