#include "tslam/estimation/ekf.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "ekf_models.hpp"

namespace tslam::estimation {

namespace {

using namespace ekf_detail;  // the state, its offsets and the Kalman update

using Measurement = std::variant<WheelVelocity, hal::ImuSample, VoIncrement, OdometryIncrement>;

// Outcomes of the (up to two) sensors one measurement feeds.
struct Outcomes {
  std::array<std::optional<SensorId>, 2> sensor;
  std::array<Outcome, 2> outcome{Outcome::skipped, Outcome::skipped};
};

struct Entry {
  hal::Time stamp;
  Measurement measurement;
  State posterior;
  Outcomes outcomes;
};

bool allFinite(const Eigen::Ref<const Eigen::MatrixXd>& m) { return m.allFinite(); }

std::string seconds(double s) {
  std::ostringstream out;
  out << s << " s";
  return out.str();
}



// The filter carries the pose error xi = (rho, phi) to first order. An
// error driven by a steady twist error (a wheel yaw calibration, a gyro
// bias) has, to second order (BCH), the translation rho - (1/6) phi x rho:
// with tens of degrees of heading error that is metres along the track,
// far beyond the first-order along-track sigma, so the first-order
// covariance alone is overconfident there. Its second moment E[c c^T], c = (1/6) phi x rho,
// with (rho, phi) ~ N(0, P) (Isserlis: mean and spread). Exact for a
// steady twist error, zero for a heading error present from the start, so
// conservative there; negligible when the heading is known to a few degrees.
Eigen::Matrix3d secondOrderTranslationMoment(const Matrix6d& P) {
  const Eigen::Matrix3d P_rr = P.topLeftCorner<3, 3>(), P_pp = P.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d P_pr = P.bottomLeftCorner<3, 3>();  // E[phi rho^T]
  // The two (j, k, sign) with eps_ijk != 0 for each i.
  constexpr int kCross[3][2][2] = {{{1, 2}, {2, 1}}, {{2, 0}, {0, 2}}, {{0, 1}, {1, 0}}};
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i)
    for (int l = 0; l < 3; ++l)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          const int j = kCross[i][a][0], k = kCross[i][a][1], m = kCross[l][b][0], n = kCross[l][b][1];
          const double sign = (a == 0 ? 1.0 : -1.0) * (b == 0 ? 1.0 : -1.0);
          // E[phi_j rho_k phi_m rho_n] of a zero-mean Gaussian.
          M(i, l) += sign * (P_pr(j, k) * P_pr(m, n) + P_pp(j, m) * P_rr(k, n) + P_pr(j, n) * P_pr(m, k));
        }
  return M / 36.0;
}

PoseEstimate poseOf(const State& s) {
  PoseEstimate pose;
  static_cast<PoseTwist&>(pose) = poseTwistOf(s);
  pose.covariance = s.P.topLeftCorner<6, 6>();  // the state's own pose error: T Exp(xi)
  pose.covariance.topLeftCorner<3, 3>() += secondOrderTranslationMoment(pose.covariance);
  return pose;
}

PoseEstimate interpolate(const PoseEstimate& a, const PoseEstimate& b, hal::Time t) {
  const double alpha = hal::toSeconds(t - a.stamp) / hal::toSeconds(b.stamp - a.stamp);
  PoseEstimate out;
  out.stamp = t;
  const Eigen::Quaterniond qa(a.T_odom_robot.linear()), qb(b.T_odom_robot.linear());
  out.T_odom_robot.linear() = qa.slerp(alpha, qb).toRotationMatrix();
  out.T_odom_robot.translation() = (1 - alpha) * a.T_odom_robot.translation() + alpha * b.T_odom_robot.translation();
  out.covariance = (1 - alpha) * a.covariance + alpha * b.covariance;
  out.v_robot = (1 - alpha) * a.v_robot + alpha * b.v_robot;
  out.w_robot = (1 - alpha) * a.w_robot + alpha * b.w_robot;
  return out;
}

}  // namespace

const char* toString(SensorId id) noexcept {
  switch (id) {
    case SensorId::wheel: return "wheel";
    case SensorId::gyro: return "gyro";
    case SensorId::gravity: return "gravity";
    case SensorId::vo: return "vo";
    case SensorId::odometry: return "odometry";
  }
  return "?";
}

const char* toString(Outcome outcome) noexcept {
  switch (outcome) {
    case Outcome::accepted: return "accepted";
    case Outcome::gated: return "gated";
    case Outcome::disabled: return "disabled";
    case Outcome::skipped: return "skipped";
    case Outcome::invalid: return "invalid";
    case Outcome::time_backwards: return "time_backwards";
    case Outcome::too_old: return "too_old";
  }
  return "?";
}

struct Ekf::Impl : ekf_detail::FilterModels {
  State start;                          // the state before the first measurement, stamp unset
  std::optional<State> base;            // posterior just before the oldest kept entry
  std::optional<hal::Time> start_time;  // stamp of the first measurement
  std::deque<Entry> entries;            // time-ordered
  std::deque<PoseEstimate> new_poses;   // at most config.pose_stream_capacity
  std::array<SensorStatus, kSensorCount> status{};
  // Newest stamp received per stream (wheel, imu, vo, odometry): each
  // stream's own stamps must increase.
  std::array<std::optional<hal::Time>, 4> last_stream_stamp{};
  std::uint64_t refiltered = 0;

  Impl(EkfConfig c, const Eigen::Isometry3d& T_odom_robot_start) : FilterModels(std::move(c)) {
    start.p = T_odom_robot_start.translation();
    start.R = T_odom_robot_start.linear();
    start.P = MatrixNd::Zero();
    start.P.diagonal().segment<3>(kP).setConstant(1e-12);
    const double att = config.initial_attitude_sigma_rad * config.initial_attitude_sigma_rad;
    start.P.diagonal().segment<3>(kTheta) << att, att, 1e-12;
    start.P.diagonal().segment<6>(kV).setConstant(config.initial_velocity_sigma_m_s *
                                                  config.initial_velocity_sigma_m_s);
    start.P.diagonal().segment<3>(kBg).setConstant(config.gyro_bias_sigma_rad_s * config.gyro_bias_sigma_rad_s);
    start.P.diagonal().segment<3>(kBa).setConstant(config.accel_bias_sigma_m_s2 * config.accel_bias_sigma_m_s2);
    start.P.diagonal().segment<3>(kC) << config.wheel_scale_sigma * config.wheel_scale_sigma,
        config.wheel_lateral_sigma * config.wheel_lateral_sigma,
        config.wheel_yaw_sigma_rad_m * config.wheel_yaw_sigma_rad_m;
    start.P.diagonal().segment<3>(kVb).setConstant(config.vo_bias_translation_sigma * config.vo_bias_translation_sigma);
    start.P.diagonal().segment<3>(kVb + 3).setConstant(config.vo_bias_rotation_sigma_rad_m *
                                                       config.vo_bias_rotation_sigma_rad_m);
    for (std::size_t i = 0; i < kSensorCount; ++i) {
      status[i].id = static_cast<SensorId>(i);
      status[i].enabled = use(status[i].id).enabled;
    }
  }

  const SensorUse& use(SensorId id) const {
    switch (id) {
      case SensorId::wheel: return config.wheel;
      case SensorId::gyro: return config.gyro;
      case SensorId::gravity: return config.gravity;
      case SensorId::odometry: return config.odometry;
      case SensorId::vo: break;
    }
    return config.vo;
  }

  const State& newest() const { return entries.empty() ? *base : entries.back().posterior; }

  // The posterior at a stamp among the entries before `end`, if kept.
  const State* posteriorAt(hal::Time t, std::size_t end) const {
    const auto first = entries.begin(), last = entries.begin() + static_cast<std::ptrdiff_t>(end);
    const auto it = std::lower_bound(first, last, t, [](const Entry& e, hal::Time x) { return e.stamp < x; });
    return it != last && it->stamp == t ? &it->posterior : nullptr;
  }

  // Predicts to the measurement's time and applies it. `reported` is the
  // verdict of the message's main sensor (IMU: the gyro, unless disabled).
  // `index`: the entry's place (earlier entries hold their posteriors).
  Outcomes apply(State& s, const Measurement& m, UpdateResult& reported, std::size_t index) const {
    Outcomes o;
    auto run = [&](int slot, SensorId id, auto&& update) {
      o.sensor[slot] = id;
      UpdateResult r =
          use(id).enabled ? update() : rejection(Outcome::disabled, std::string(toString(id)) + " disabled");
      o.outcome[slot] = r.outcome;
      return r;
    };
    predict(s, std::visit([](const auto& x) { return x.stamp; }, m));
    if (const auto* w = std::get_if<WheelVelocity>(&m)) {
      reported = run(0, SensorId::wheel, [&] { return updateWheel(s, *w); });
    } else if (const auto* imu = std::get_if<hal::ImuSample>(&m)) {
      updateAccelerationEstimate(s);
      UpdateResult gyro = run(0, SensorId::gyro, [&] { return updateGyro(s, *imu); });
      UpdateResult gravity = run(1, SensorId::gravity, [&] { return updateGravity(s, *imu); });
      reported = config.gyro.enabled ? gyro : gravity;
    } else if (const auto* vo = std::get_if<VoIncrement>(&m)) {
      reported = run(0, SensorId::vo, [&] { return updateVo(s, *vo); });
    } else if (const auto* odometry = std::get_if<OdometryIncrement>(&m)) {
      const State* at_start = posteriorAt(odometry->stamp_from, index);
      reported = run(0, SensorId::odometry, [&] { return updateOdometry(s, *odometry, at_start); });
    }
    return o;
  }

  void count(const Entry& e, int sign) {
    for (int i = 0; i < 2; ++i) {
      if (!e.outcomes.sensor[i]) continue;
      auto& st = status[static_cast<std::size_t>(*e.outcomes.sensor[i])];
      if (e.outcomes.outcome[i] == Outcome::accepted) {
        st.accepted += static_cast<std::uint64_t>(sign);
        if (sign > 0 && (!st.last_accepted || *st.last_accepted < e.stamp)) st.last_accepted = e.stamp;
      } else if (e.outcomes.outcome[i] == Outcome::gated) {
        st.gated += static_cast<std::uint64_t>(sign);
      }
    }
  }

  UpdateResult add(const Measurement& m, std::size_t stream, SensorId id) {
    const hal::Time stamp = std::visit([](const auto& x) { return x.stamp; }, m);
    if (auto& last = last_stream_stamp[stream]; last && stamp <= *last) {
      const double back = hal::toSeconds(*last - stamp);
      return reject(id, back == 0 ? Outcome::invalid : Outcome::time_backwards,
                    std::string(toString(id)) + (back == 0 ? ": zero-length interval (same stamp as the previous one)"
                                                           : ": time went backwards by " + seconds(back)));
    }
    if (!base) {
      base = start;
      base->t = stamp;
      start_time = stamp;
    }
    const hal::Time newest_time = newest().t;
    if (stamp < base->t || hal::toSeconds(newest_time - stamp) > config.reorder_window_s)
      return reject(id, Outcome::too_old,
                    std::string(toString(id)) + ": " + seconds(hal::toSeconds(newest_time - stamp)) +
                        " older than the newest measurement (reorder window " + seconds(config.reorder_window_s) + ")");
    last_stream_stamp[stream] = stamp;
    const auto later = std::upper_bound(entries.begin(), entries.end(), stamp,
                                        [](hal::Time t, const Entry& e) { return t < e.stamp; });
    const auto index = static_cast<std::size_t>(later - entries.begin());
    entries.insert(later, Entry{stamp, m, {}, {}});
    UpdateResult result = refilterFrom(index);
    if (std::holds_alternative<hal::ImuSample>(m)) keepStreamPose(entries[index].posterior);
    prune();
    return result;
  }

  void keepStreamPose(const State& posterior) {
    if (config.pose_stream_capacity == 0) return;
    if (new_poses.size() == config.pose_stream_capacity) new_poses.pop_front();
    new_poses.push_back(poseOf(posterior));
  }

  // Re-applies entries[index..] starting from the posterior before them.
  UpdateResult refilterFrom(std::size_t index) {
    State s = index == 0 ? *base : entries[index - 1].posterior;
    UpdateResult first;
    for (std::size_t i = index; i < entries.size(); ++i) {
      Entry& e = entries[i];
      if (i != index) {
        count(e, -1);
        ++refiltered;
      }
      UpdateResult r;
      e.outcomes = apply(s, e.measurement, r, i);
      e.posterior = s;
      count(e, +1);
      if (i == index) first = r;
    }
    if (first.outcome != Outcome::accepted && first.outcome != Outcome::skipped && first.outcome != Outcome::disabled)
      status[static_cast<std::size_t>(*entries[index].outcomes.sensor[0])].last_rejection = first.reason;
    return first;
  }

  void prune() {
    const double keep = std::max(config.reorder_window_s, config.pose_window_s);
    while (entries.size() > 1 && hal::toSeconds(entries.back().stamp - entries.front().stamp) > keep) {
      base = entries.front().posterior;
      entries.pop_front();
    }
  }

  UpdateResult reject(SensorId id, Outcome outcome, std::string reason) {
    auto& st = status[static_cast<std::size_t>(id)];
    ++st.rejected;
    st.last_rejection = reason;
    return rejection(outcome, std::move(reason));
  }
};

Ekf::Ekf(EkfConfig config, Eigen::Isometry3d T_odom_robot_start)
    : impl_(std::make_unique<Impl>(std::move(config), T_odom_robot_start)) {}
Ekf::~Ekf() = default;
Ekf::Ekf(Ekf&&) noexcept = default;
Ekf& Ekf::operator=(Ekf&&) noexcept = default;

UpdateResult Ekf::addWheel(const WheelVelocity& m) {
  if (!m.v_robot.allFinite() || !std::isfinite(m.yaw_rate_rad_s) || !allFinite(m.covariance))
    return impl_->reject(SensorId::wheel, Outcome::invalid, "wheel: NaN or infinite velocity or covariance");
  if ((m.covariance.diagonal().array() <= 0).any())
    return impl_->reject(SensorId::wheel, Outcome::invalid, "wheel: covariance diagonal not positive");
  return impl_->add(m, 0, SensorId::wheel);
}

UpdateResult Ekf::addImu(const hal::ImuSample& m) {
  if (!m.angular_velocity_rad_s.allFinite() || !m.linear_acceleration_m_s2.allFinite())
    return impl_->reject(SensorId::gyro, Outcome::invalid, "imu: NaN or infinite angular rate or acceleration");
  return impl_->add(m, 1, SensorId::gyro);
}

UpdateResult Ekf::addVo(const VoIncrement& m) {
  if (!m.T_from_to_camera.matrix().allFinite() || !allFinite(m.covariance))
    return impl_->reject(SensorId::vo, Outcome::invalid, "vo: NaN or infinite motion or covariance");
  if ((m.covariance.diagonal().array() <= 0).any())
    return impl_->reject(SensorId::vo, Outcome::invalid, "vo: covariance diagonal not positive");
  if (m.stamp <= m.stamp_from)
    return impl_->reject(SensorId::vo, Outcome::invalid,
                         m.stamp == m.stamp_from ? "vo: zero-length interval between the two frames"
                                                 : "vo: interval ends before it starts");
  return impl_->add(m, 2, SensorId::vo);
}

UpdateResult Ekf::addOdometry(const OdometryIncrement& m) {
  if (!m.T_from_to_robot.matrix().allFinite() || !allFinite(m.covariance))
    return impl_->reject(SensorId::odometry, Outcome::invalid, "odometry: NaN or infinite motion or covariance");
  if ((m.covariance.diagonal().array() <= 0).any())
    return impl_->reject(SensorId::odometry, Outcome::invalid, "odometry: covariance diagonal not positive");
  if (m.stamp <= m.stamp_from)
    return impl_->reject(SensorId::odometry, Outcome::invalid,
                         m.stamp == m.stamp_from ? "odometry: zero-length interval between the two poses"
                                                 : "odometry: interval ends before it starts");
  return impl_->add(m, 3, SensorId::odometry);
}

std::optional<hal::Time> Ekf::oldestTime() const {
  if (!impl_->base) return std::nullopt;
  return impl_->base->t;
}

std::optional<hal::Time> Ekf::newestTime() const {
  if (!impl_->base) return std::nullopt;
  return impl_->newest().t;
}

std::optional<PoseEstimate> Ekf::latest() const {
  if (!impl_->base) return std::nullopt;
  return poseOf(impl_->newest());
}

std::optional<PoseEstimate> Ekf::poseAt(hal::Time t) const {
  const auto& I = *impl_;
  if (!I.base || t < I.base->t) return std::nullopt;
  const State& newest = I.newest();
  if (t >= newest.t) {
    if (hal::toSeconds(t - newest.t) > I.config.max_extrapolation_s) return std::nullopt;
    State s = newest;
    I.predict(s, t);
    return poseOf(s);
  }
  const auto later =
      std::upper_bound(I.entries.begin(), I.entries.end(), t, [](hal::Time x, const Entry& e) { return x < e.stamp; });
  const State& before = later == I.entries.begin() ? *I.base : std::prev(later)->posterior;
  if (before.t == t) return poseOf(before);
  return interpolate(poseOf(before), poseOf(later->posterior), t);
}

std::optional<PoseTwist> Ekf::latestPoseTwist() const {
  if (!impl_->base) return std::nullopt;
  return poseTwistOf(impl_->newest());
}

std::vector<PoseEstimate> Ekf::takeNewPoses() {
  std::vector<PoseEstimate> out(impl_->new_poses.begin(), impl_->new_poses.end());
  impl_->new_poses.clear();
  return out;
}

std::array<SensorStatus, kSensorCount> Ekf::status() const {
  auto out = impl_->status;
  if (!impl_->base) return out;
  const hal::Time now = impl_->newest().t;
  for (auto& st : out) {
    const double timeout = impl_->use(st.id).timeout_s;
    const hal::Time since = st.last_accepted ? *st.last_accepted : *impl_->start_time;
    st.stale = st.enabled && hal::toSeconds(now - since) > timeout;
  }
  return out;
}

std::uint64_t Ekf::refilteredMeasurements() const noexcept { return impl_->refiltered; }

Eigen::MatrixXd Ekf::stateCovariance() const { return impl_->base ? impl_->newest().P : impl_->start.P; }

Eigen::Vector3d Ekf::gyroBias() const { return impl_->base ? impl_->newest().bg : Eigen::Vector3d::Zero(); }
Eigen::Vector3d Ekf::accelBias() const { return impl_->base ? impl_->newest().ba : Eigen::Vector3d::Zero(); }
Eigen::Vector3d Ekf::wheelCalibration() const { return impl_->base ? impl_->newest().c : Eigen::Vector3d::Zero(); }
Vector6d Ekf::voBias() const { return impl_->base ? impl_->newest().vb : Vector6d::Zero(); }

const EkfConfig& Ekf::config() const noexcept { return impl_->config; }

}  // namespace tslam::estimation
