#include "tslam/geometry/rotation.hpp"
#include "tslam/hal/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <thread>

#include "random.hpp"
#include "sensor_models.hpp"
#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/codec/xsens_mt.hpp"

namespace tslam::hal::sim {

namespace vlp = tslam::hal::codec::vlp16;
namespace xs = tslam::hal::codec::xsens;

namespace {

// One sensor stream: messages in stamp order, produced lazily.
class Stream {
 public:
  explicit Stream(std::string name) : name_(std::move(name)) {}
  virtual ~Stream() = default;
  // Stamp of the next message; nullopt when the stream is exhausted.
  virtual std::optional<Time> peek() = 0;
  virtual SensorMessage pop() = 0;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

// A stream whose messages are generated in batches into a queue.
class QueuedStream : public Stream {
 public:
  using Stream::Stream;
  std::optional<Time> peek() final {
    while (queue_.empty() && !finished_) refill();
    if (queue_.empty()) return std::nullopt;
    return stampOf(queue_.front());
  }
  SensorMessage pop() final {
    SensorMessage m = std::move(queue_.front());
    queue_.pop_front();
    return m;
  }

 protected:
  virtual void refill() = 0;
  std::deque<SensorMessage> queue_;
  bool finished_ = false;
};

Time sampleTime(std::uint64_t i, double rate_hz) { return timeFromSeconds(static_cast<double>(i) / rate_hz); }

// Wheel encoders: exact wheel rotation from the trajectory, per-wheel scale
// error, slip episodes, integer ticks, sent as CiA 402 TPDO1 CAN frames and
// decoded back by the codec the CAN backend uses.
class EncoderStream final : public QueuedStream {
 public:
  EncoderStream(const SensorContext& ctx) : QueuedStream("encoders"), ctx_(ctx), c_(ctx.config->encoders) {
    const PlatformConfig& p = ctx.config->platform;
    wheels_ = p.kind == "mecanum" ? 4 : 2;
    Rng rng = Rng::keyed(ctx.config->seed, kKeyEncoders, 0);
    for (int w = 0; w < wheels_; ++w) radius_[w] = p.wheel_radius_m * (1.0 + rng.normal(c_.scale_error_sigma));
    // Slip episodes: a Poisson process in time at the cruise speed's rate.
    const double per_second = c_.slip_episodes_per_km * ctx.config->trajectory.speed_m_s / 1000.0;
    for (double t = 0; per_second > 0;) {
      t += -std::log(1 - rng.uniform()) / per_second;
      if (t > ctx.config->duration_s) break;
      slips_.push_back({t, t + c_.slip_duration_s, static_cast<int>(rng.uniform() * wheels_)});
    }
    previous_pose_ = ctx.trajectory->T_world_robot(Time{});
  }

 private:
  struct Slip {
    double begin, end;
    int wheel;
  };

  void refill() override {
    const Time t = sampleTime(index_, c_.rate_hz);
    if (t > ctx_.trajectory->endTime()) {
      finished_ = true;
      return;
    }
    if (index_ > 0) integrate(toSeconds(sampleTime(index_ - 1, c_.rate_hz)), toSeconds(t));
    EncoderTicks msg;
    msg.stamp = t;
    msg.wheel_count = static_cast<std::uint8_t>(wheels_);
    const double dt = 1.0 / c_.rate_hz;
    for (int w = 0; w < wheels_; ++w) {
      const auto ticks =
          static_cast<std::int64_t>(std::floor(angle_[w] / (2 * std::numbers::pi) * c_.ticks_per_revolution));
      codec::WheelPdo pdo;
      pdo.node_id = static_cast<std::uint8_t>(c_.can_node_base + w);
      pdo.position_ticks = static_cast<std::int32_t>(static_cast<std::uint32_t>(ticks));
      pdo.velocity_ticks_s = static_cast<std::int32_t>(std::lround(static_cast<double>(ticks - last_ticks_[w]) / dt));
      last_ticks_[w] = ticks;
      const auto decoded = codec::decodeWheelPdo(codec::encodeWheelPdo(pdo));
      msg.position_ticks[static_cast<std::size_t>(w)] = unwrap_[w].update(decoded->position_ticks);
    }
    queue_.push_back(msg);
    ++index_;
  }

  // Wheel rotation between two samples from the body motion (sub-stepped).
  void integrate(double ta, double tb) {
    const PlatformConfig& p = ctx_.config->platform;
    constexpr int kSubsteps = 4;
    for (int i = 1; i <= kSubsteps; ++i) {
      const double t = ta + (tb - ta) * i / kSubsteps;
      const Eigen::Isometry3d pose = ctx_.trajectory->T_world_robot(timeFromSeconds(t));
      const Eigen::Isometry3d step = previous_pose_.inverse() * pose;
      previous_pose_ = pose;
      const double dx = step.translation().x(), dy = step.translation().y();
      const double dyaw = geometry::yawOf(step.linear());
      std::array<double, 4> roll{};
      if (wheels_ == 2) {
        roll = {dx - 0.5 * p.track_width_m * dyaw, dx + 0.5 * p.track_width_m * dyaw, 0, 0};
      } else {  // mecanum, order FL, FR, RL, RR
        const double k = 0.5 * (p.track_width_m + p.wheelbase_m);
        roll = {dx - dy - k * dyaw, dx + dy + k * dyaw, dx + dy - k * dyaw, dx - dy + k * dyaw};
      }
      for (int w = 0; w < wheels_; ++w) angle_[w] += roll[static_cast<std::size_t>(w)] / radius_[w] * slipFactor(w, t);
    }
  }

  double slipFactor(int wheel, double t) const {
    for (const Slip& s : slips_)
      if (s.wheel == wheel && t >= s.begin && t < s.end) return 1.0 + c_.slip_fraction;
    return 1.0;
  }

  const SensorContext& ctx_;
  const EncoderSimConfig& c_;
  int wheels_ = 4;
  std::array<double, 4> radius_{}, angle_{};
  std::array<std::int64_t, 4> last_ticks_{};
  std::array<codec::TickUnwrapper, 4> unwrap_{};
  std::vector<Slip> slips_;
  Eigen::Isometry3d previous_pose_;
  std::uint64_t index_ = 0;
};

// IMU: angular rate and specific force from the trajectory (finite
// differences of the analytic pose), white noise and bias random walks,
// sent as Xsens MTData2 bytes and parsed back.
class ImuStream final : public QueuedStream {
 public:
  explicit ImuStream(const SensorContext& ctx) : QueuedStream("imu"), ctx_(ctx), c_(ctx.config->imu) {
    Rng rng = Rng::keyed(ctx.config->seed, kKeyImu, 0);
    for (int i = 0; i < 3; ++i) {
      gyro_bias_[i] = rng.normal(c_.gyro_initial_bias_sigma);
      accel_bias_[i] = rng.normal(c_.accel_initial_bias_sigma);
    }
  }

 private:
  void refill() override {
    const Time t = sampleTime(index_, c_.rate_hz);
    if (t > ctx_.trajectory->endTime()) {
      finished_ = true;
      return;
    }
    const double ts = toSeconds(t), dt = 1.0 / c_.rate_hz;
    Rng rng = Rng::keyed(ctx_.config->seed, kKeyImu, index_ + 1);
    for (int i = 0; i < 3; ++i) {
      gyro_bias_[i] += rng.normal(c_.gyro_bias_random_walk * std::sqrt(dt));
      accel_bias_[i] += rng.normal(c_.accel_bias_random_walk * std::sqrt(dt));
    }
    Eigen::Vector3d gyro, accel;
    truth(ts, gyro, accel);
    for (int i = 0; i < 3; ++i) {
      gyro[i] += gyro_bias_[i] + rng.normal(c_.gyro_noise_density * std::sqrt(c_.rate_hz));
      accel[i] += accel_bias_[i] + rng.normal(c_.accel_noise_density * std::sqrt(c_.rate_hz));
    }
    xs::MtData2Sample sample;
    sample.packet_counter = static_cast<std::uint16_t>(index_ & 0xFFFF);
    sample.sample_time_fine = static_cast<std::uint32_t>(std::llround(ts * xs::kSampleTimeFineHz) & 0xFFFFFFFF);
    sample.acceleration_m_s2 = accel.cast<float>();
    sample.rate_of_turn_rad_s = gyro.cast<float>();
    framer_.feed(xs::encodeMessage(xs::encodeMtData2(sample)));
    while (auto message = framer_.next()) {
      const auto decoded = xs::decodeMtData2(*message);
      if (!decoded || !decoded->acceleration_m_s2 || !decoded->rate_of_turn_rad_s) continue;
      ImuSample out;
      out.stamp = t;
      out.angular_velocity_rad_s = decoded->rate_of_turn_rad_s->cast<double>();
      out.linear_acceleration_m_s2 = decoded->acceleration_m_s2->cast<double>();
      queue_.push_back(out);
    }
    ++index_;
  }

  // Noiseless angular velocity and specific force in the IMU frame.
  void truth(double t, Eigen::Vector3d& gyro, Eigen::Vector3d& accel) const {
    constexpr double h = 1e-3;
    auto imuPose = [&](double ti) { return ctx_.trajectory->T_world_robot(timeFromSeconds(ti)) * ctx_.T_robot_imu; };
    const Eigen::Isometry3d before = imuPose(t - h), now = imuPose(t), after = imuPose(t + h);
    const Eigen::AngleAxisd turn(before.linear().transpose() * after.linear());
    const Eigen::Vector3d omega_mid = turn.axis() * turn.angle() / (2 * h);  // IMU frame at t-h; rotated by O(h)
    gyro = now.linear().transpose() * before.linear() * omega_mid;
    const Eigen::Vector3d a_world = (after.translation() - 2 * now.translation() + before.translation()) / (h * h);
    accel = now.linear().transpose() * (a_world + Eigen::Vector3d(0, 0, c_.gravity_m_s2));
  }

  const SensorContext& ctx_;
  const ImuSimConfig& c_;
  std::array<double, 3> gyro_bias_{}, accel_bias_{};
  xs::XbusFramer framer_;
  std::uint64_t index_ = 0;
};

// VLP-16: firing sequences cast into the world, packed into 1206-byte
// packets and assembled into scans by the codec's ScanAssembler.
class LidarStream final : public Stream {
 public:
  explicit LidarStream(const SensorContext& ctx)
      : Stream("lidar"),
        ctx_(ctx),
        want_scans_(ctx.config->lidar.output != "packets"),
        want_packets_(ctx.config->lidar.output != "scans") {}

  std::optional<Time> peek() override {
    for (;;) {
      if (!queue_.empty() && (finished_ || stampOf(queue_.front()) <= lowerBound())) return stampOf(queue_.front());
      if (queue_.empty() && finished_) return std::nullopt;
      producePacket();
    }
  }
  SensorMessage pop() override {
    SensorMessage m = std::move(queue_.front());
    queue_.pop_front();
    return m;
  }

 private:
  // No message produced later can be stamped before this.
  Time lowerBound() const {
    Time bound = packetStamp(packet_);
    if (want_scans_)
      if (auto pending = assembler_.pendingStamp()) bound = std::min(bound, *pending);
    return bound;
  }
  static Time packetStamp(std::uint64_t p) {
    return timeFromSeconds(static_cast<double>(p * vlp::kSequencesPerPacket) * vlp::kSequenceSeconds);
  }

  void producePacket() {
    const Time stamp = packetStamp(packet_);
    if (stamp > ctx_.trajectory->endTime()) {
      finished_ = true;  // the last, incomplete rotation is dropped
      return;
    }
    vlp::PacketFields fields;
    std::array<LidarFiring, 16> firings;
    for (std::size_t s = 0; s < vlp::kSequencesPerPacket; ++s) {
      castSequence(ctx_, packet_ * vlp::kSequencesPerPacket + s, firings, hint_);
      if (s % 2 == 0)
        fields.azimuth_cdeg[s / 2] = static_cast<std::uint16_t>(std::lround(firings[0].azimuth_deg * 100.0) % 36000);
      for (std::size_t l = 0; l < vlp::kLasers; ++l) fields.returns[s][l] = toRaw(firings[l]);
    }
    fields.timestamp_us = static_cast<std::uint32_t>((toNanoseconds(stamp) / 1000) % 3'600'000'000LL);
    LidarPacket packet{stamp, vlp::encodePacket(fields)};
    ++packet_;
    if (want_scans_)
      if (std::optional<LidarScan> scan = assembler_.add(packet)) insertByStamp(std::move(*scan));
    if (want_packets_) queue_.push_back(std::move(packet));
  }

  static vlp::RawReturn toRaw(const LidarFiring& f) {
    if (f.range_m <= 0) return {};
    return {static_cast<std::uint16_t>(std::clamp(std::lround(f.range_m / vlp::kDistanceUnitM), 1L, 65535L)),
            f.reflectivity};
  }

  void insertByStamp(SensorMessage m) {
    const Time t = stampOf(m);
    auto it = std::find_if(queue_.begin(), queue_.end(), [&](const SensorMessage& q) { return stampOf(q) > t; });
    queue_.insert(it, std::move(m));
  }

  const SensorContext& ctx_;
  bool want_scans_, want_packets_;
  vlp::ScanAssembler assembler_;
  std::deque<SensorMessage> queue_;
  std::uint64_t packet_ = 0;
  int hint_ = -1;
  bool finished_ = false;
};

class CameraStream final : public QueuedStream {
 public:
  explicit CameraStream(const SensorContext& ctx) : QueuedStream("camera"), ctx_(ctx) {}

 private:
  void refill() override {
    const Time t = sampleTime(index_, ctx_.config->camera.rate_hz);
    if (t > ctx_.trajectory->endTime()) {
      finished_ = true;
      return;
    }
    queue_.push_back(renderFrame(ctx_, t, index_));
    ++index_;
  }
  const SensorContext& ctx_;
  std::uint64_t index_ = 0;
};

// Radiation probe: Poisson counts of the dose-rate field along the path,
// one reading per interval; optionally every count as a GPIO pulse.
class RadiationStream final : public QueuedStream {
 public:
  explicit RadiationStream(const SensorContext& ctx)
      : QueuedStream("radiation"), ctx_(ctx), c_(ctx.config->radiation) {}

 private:
  void refill() override {
    const double interval = 1.0 / c_.probe_rate_hz;
    const double t0 = static_cast<double>(index_) * interval, t1 = t0 + interval;
    if (timeFromSeconds(t1) > ctx_.trajectory->endTime()) {
      finished_ = true;
      return;
    }
    Rng rng = Rng::keyed(ctx_.config->seed, kKeyRadiation, index_);
    constexpr int kSubsteps = 10;
    std::vector<double> pulses;
    std::uint64_t counts = 0;
    for (int i = 0; i < kSubsteps; ++i) {
      const double a = t0 + interval * i / kSubsteps, b = a + interval / kSubsteps;
      const Eigen::Vector3d p = ctx_.trajectory->T_world_robot(timeFromSeconds(0.5 * (a + b))).translation();
      const double mean = ctx_.world_public->doseRate_uSv_h(p) * c_.sensitivity_cps_per_uSv_h * (b - a);
      const std::uint64_t n = rng.poisson(mean);
      counts += n;
      if (c_.gpio_pulses)
        for (std::uint64_t k = 0; k < n; ++k) pulses.push_back(rng.uniform(a, b));
    }
    if (c_.gpio_pulses) queuePulses(pulses);
    RadiationReading r;
    r.stamp = timeFromSeconds(t1);
    r.counts = static_cast<std::uint32_t>(counts);
    r.interval_s = interval;
    r.dose_rate_uSv_h = static_cast<double>(counts) / interval / c_.sensitivity_cps_per_uSv_h;
    queue_.push_back(r);
    ++index_;
  }

  // Pulses 10 us wide; pulses closer than that to the previous one are
  // merged into it, as the counter's dead time would.
  void queuePulses(std::vector<double>& pulses) {
    std::sort(pulses.begin(), pulses.end());
    std::vector<GpioEdgeEvent> edges;
    double last_fall = -1;
    for (double t : pulses) {
      if (t < last_fall + 1e-6) continue;
      last_fall = t + 10e-6;
      edges.push_back({timeFromSeconds(t), static_cast<std::uint32_t>(c_.gpio_line), Edge::rising});
      edges.push_back({timeFromSeconds(last_fall), static_cast<std::uint32_t>(c_.gpio_line), Edge::falling});
    }
    for (const GpioEdgeEvent& e : edges) queue_.push_back(e);
  }

  const SensorContext& ctx_;
  const RadiationSimConfig& c_;
  std::uint64_t index_ = 0;
};

}  // namespace

struct Simulator::Impl {
  SimConfig config;
  World world;
  Trajectory trajectory;
  SensorContext ctx;
  std::vector<std::unique_ptr<Stream>> streams;
  std::vector<Health> health;
  std::chrono::steady_clock::time_point wall_start;
  bool started = false;

  explicit Impl(const SimConfig& c) : config(c), world(config), trajectory(world, config) {
    ctx.config = &config;
    ctx.world = &world.impl();
    ctx.world_public = &world;
    ctx.trajectory = &trajectory;
    ctx.T_robot_lidar = toIsometry(config.lidar_mount);
    ctx.T_robot_camera = toIsometry(config.camera_mount);
    ctx.T_robot_imu = toIsometry(config.imu_mount);
    ctx.intrinsics = makeIntrinsics(config.camera);
    if (config.encoders.enabled) streams.push_back(std::make_unique<EncoderStream>(ctx));
    if (config.imu.enabled) streams.push_back(std::make_unique<ImuStream>(ctx));
    if (config.lidar.enabled) streams.push_back(std::make_unique<LidarStream>(ctx));
    if (config.camera.enabled) streams.push_back(std::make_unique<CameraStream>(ctx));
    if (config.radiation.enabled) streams.push_back(std::make_unique<RadiationStream>(ctx));
    health.resize(streams.size());
    for (Health& h : health) h.state = HealthState::ok;
  }

  void pace(Time stamp) {
    if (config.real_time_factor <= 0) return;
    if (!started) {
      wall_start = std::chrono::steady_clock::now();
      started = true;
    }
    const auto due = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(toSeconds(stamp) / config.real_time_factor));
    std::this_thread::sleep_until(due);
  }
};

Simulator::Simulator(const SimConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Simulator::~Simulator() = default;

std::optional<SensorMessage> Simulator::next() {
  std::size_t best = impl_->streams.size();
  Time best_time{};
  for (std::size_t i = 0; i < impl_->streams.size(); ++i) {
    const std::optional<Time> t = impl_->streams[i]->peek();
    if (t && (best == impl_->streams.size() || *t < best_time)) {
      best = i;
      best_time = *t;
    }
  }
  if (best == impl_->streams.size()) return std::nullopt;
  impl_->pace(best_time);
  Health& h = impl_->health[best];
  ++h.messages;
  h.last_data = best_time;
  return impl_->streams[best]->pop();
}

std::vector<StreamHealth> Simulator::health() const {
  std::vector<StreamHealth> out;
  for (std::size_t i = 0; i < impl_->streams.size(); ++i) out.push_back({impl_->streams[i]->name(), impl_->health[i]});
  return out;
}

const SimConfig& Simulator::config() const noexcept { return impl_->config; }
const World& Simulator::world() const noexcept { return impl_->world; }
const Trajectory& Simulator::trajectory() const noexcept { return impl_->trajectory; }
Eigen::Isometry3d Simulator::T_world_robot(Time t) const { return impl_->trajectory.T_world_robot(t); }
Time Simulator::endTime() const noexcept { return impl_->trajectory.endTime(); }
Eigen::Isometry3d Simulator::T_robot_lidar() const { return impl_->ctx.T_robot_lidar; }
Eigen::Isometry3d Simulator::T_robot_camera() const { return impl_->ctx.T_robot_camera; }
Eigen::Isometry3d Simulator::T_robot_imu() const { return impl_->ctx.T_robot_imu; }
CameraIntrinsics Simulator::cameraIntrinsics() const { return impl_->ctx.intrinsics; }

void Simulator::castFiringSequence(std::uint64_t sequence_index, std::vector<LidarFiring>& out) const {
  std::array<LidarFiring, 16> firings;
  int hint = -1;
  castSequence(impl_->ctx, sequence_index, firings, hint);
  out.insert(out.end(), firings.begin(), firings.end());
}

RgbdFrame Simulator::renderCamera(Time t) const {
  const auto index = static_cast<std::uint64_t>(std::llround(toSeconds(t) * impl_->config.camera.rate_hz));
  return renderFrame(impl_->ctx, t, index);
}

}  // namespace tslam::hal::sim
