#include "tslam/hal/carmen/carmen_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <set>

#include "line_reader.hpp"

namespace tslam::hal::carmen {

namespace {

constexpr double kPi = std::numbers::pi;

// Message types the replay does not use but which are valid CARMEN lines.
const std::set<std::string, std::less<>>& knownSkippedMessages() {
  static const std::set<std::string, std::less<>> names{
      "SYNC",    "TRUEPOS", "NMEAGGA",         "NMEARMC",         "NMEA-GGA",      "NMEA-RMC",
      "SONAR",   "BUMPER",  "SCANMARK",        "POSITIONLASER",   "ROBOTLASER0",   "LASER3",
      "LASER4",  "LASER5",  "REMISSIONFLASER", "REMISSIONRLASER", "ROBOTVELOCITY", "VECTORMOVE",
      "GPSNMEA", "IMU",     "BASEVELOCITY"};
  return names;
}

// A malformed field: caught by parseLine and turned into a BadLine.
struct FieldError {
  std::string reason;
};

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// Reads the fields of one line left to right, naming each on failure.
class FieldCursor {
 public:
  explicit FieldCursor(const std::vector<std::string_view>& fields) : fields_(fields) {}

  std::size_t remaining() const { return fields_.size() - next_; }

  double number(const std::string& what) {
    const std::string_view text = take(what);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(value))
      throw FieldError{what + " is '" + std::string(text) + "': not a finite number"};
    return value;
  }

  std::size_t count(const std::string& what, std::size_t limit) {
    const std::string_view text = take(what);
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || end != text.data() + text.size() || value > limit)
      throw FieldError{what + " is '" + std::string(text) + "': not a count in 0.." + std::to_string(limit)};
    return value;
  }

  std::vector<float> values(std::size_t n, const std::string& what, bool non_negative) {
    std::vector<float> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double v = number(what + " " + std::to_string(i));
      if (non_negative && v < 0.0) throw FieldError{what + " " + std::to_string(i) + " is negative"};
      out[i] = static_cast<float>(v);
    }
    return out;
  }

  Pose2 pose(const std::string& what) {
    Pose2 p;
    p.x = number(what + " x");
    p.y = number(what + " y");
    p.theta = number(what + " theta");
    return p;
  }

  // ipc_timestamp ipc_hostname logger_timestamp: must be the last three fields.
  Time trailer() {
    if (remaining() != 3)
      throw FieldError{"expected 3 fields (ipc_timestamp hostname logger_timestamp) after the data, found " +
                       std::to_string(remaining())};
    const std::string_view text = take("ipc_timestamp");
    const auto stamp = parseTimestamp(text);
    if (!stamp) throw FieldError{"ipc_timestamp is '" + std::string(text) + "': not a timestamp"};
    next_ += 2;
    return *stamp;
  }

 private:
  std::string_view take(const std::string& what) {
    if (next_ >= fields_.size()) throw FieldError{"line ends before " + what};
    return fields_[next_++];
  }

  const std::vector<std::string_view>& fields_;
  std::size_t next_ = 1;  // fields_[0] is the message name
};

constexpr std::size_t kMaxBeams = 100000;

OdometryRecord parseOdom(FieldCursor& c, std::size_t line) {
  OdometryRecord r;
  r.line = line;
  r.odom_robot = c.pose("odometry");
  r.tv_m_s = c.number("tv");
  r.rv_rad_s = c.number("rv");
  r.accel_m_s2 = c.number("accel");
  r.stamp = r.logged_stamp = c.trailer();
  return r;
}

// FLASER/RLASER n ranges... x y theta odom_x odom_y odom_theta
LaserRecord parseOldLaser(FieldCursor& c, std::string_view name, std::size_t line) {
  LaserRecord r;
  r.message = std::string(name);
  r.slot = name == "FLASER" ? LaserSlot::front : LaserSlot::rear;
  r.line = line;
  const std::size_t n = c.count("num_readings", kMaxBeams);
  if (c.remaining() != n + 9)
    throw FieldError{"num_readings is " + std::to_string(n) + ": expected " + std::to_string(n + 9) +
                     " fields after it, found " + std::to_string(c.remaining())};
  r.ranges_m = c.values(n, "range", true);
  const BeamGeometry beams = guessBeamGeometry(n);
  r.start_angle_rad = beams.start_angle_rad;
  r.angular_resolution_rad = beams.angular_resolution_rad;
  r.odom_laser = c.pose("laser pose");
  r.odom_robot = c.pose("odometry");
  r.stamp = r.logged_stamp = c.trailer();
  return r;
}

// The header shared by RAWLASERn and ROBOTLASERn, through the ranges.
void parseLaserHeader(FieldCursor& c, LaserRecord& r) {
  c.number("laser_type");
  r.start_angle_rad = c.number("start_angle");
  const double fov = c.number("field_of_view");
  r.angular_resolution_rad = c.number("angular_resolution");
  r.max_range_m = c.number("maximum_range");
  c.number("accuracy");
  c.number("remission_mode");
  if (r.angular_resolution_rad <= 0.0 || fov <= 0.0 || fov > 2.0 * kPi + 1e-6)
    throw FieldError{"field_of_view / angular_resolution out of range"};
  if (*r.max_range_m <= 0.0) throw FieldError{"maximum_range is not positive"};
  const std::size_t n = c.count("num_readings", kMaxBeams);
  r.ranges_m = c.values(n, "range", true);
}

void parseRemissions(FieldCursor& c, LaserRecord& r) {
  const std::size_t n = c.count("num_remissions", kMaxBeams);
  if (n != 0 && n != r.ranges_m.size())
    throw FieldError{"num_remissions is " + std::to_string(n) + ", neither 0 nor num_readings"};
  r.remissions = c.values(n, "remission", false);
}

LaserRecord parseRawLaser(FieldCursor& c, std::string_view name, std::size_t line) {
  LaserRecord r;
  r.message = std::string(name);
  r.slot = static_cast<LaserSlot>(name.back() - '0');
  r.line = line;
  parseLaserHeader(c, r);
  parseRemissions(c, r);
  r.stamp = r.logged_stamp = c.trailer();
  return r;
}

// ROBOTLASERn: the header, remissions (absent in the oldest logs), then
// laser pose, robot pose, tv rv forward_safety_dist side_safety_dist [turn_axis].
LaserRecord parseRobotLaser(FieldCursor& c, std::string_view name, std::size_t line) {
  LaserRecord r;
  r.message = std::string(name);
  r.slot = name.back() == '1' ? LaserSlot::front : LaserSlot::rear;
  r.line = line;
  parseLaserHeader(c, r);
  constexpr std::size_t kOldTail = 6 + 4 + 3;  // poses, velocities+safety, trailer
  const bool old_layout = c.remaining() == kOldTail;
  if (!old_layout) parseRemissions(c, r);
  r.odom_laser = c.pose("laser pose");
  r.odom_robot = c.pose("robot pose");
  const double tv = c.number("laser_tv");
  const double rv = c.number("laser_rv");
  r.velocity = Eigen::Vector2d(tv, rv);
  c.number("forward_safety_dist");
  c.number("side_safety_dist");
  if (!old_layout) c.number("turn_axis");
  r.stamp = r.logged_stamp = c.trailer();
  return r;
}

ParamRecord parseParam(const std::vector<std::string_view>& fields) {
  // PARAM name value [ipc_timestamp] hostname logger_timestamp (old logs omit the ipc stamp)
  if (fields.size() < 3) throw FieldError{"expected PARAM name value"};
  return ParamRecord{std::string(fields[1]), std::string(fields[2])};
}

LineRecord parseFields(const std::vector<std::string_view>& fields, std::size_t line) {
  const std::string_view name = fields[0];
  FieldCursor c(fields);
  if (name == "ODOM") return parseOdom(c, line);
  if (name == "FLASER" || name == "RLASER") return parseOldLaser(c, name, line);
  if (name == "ROBOTLASER1" || name == "ROBOTLASER2") return parseRobotLaser(c, name, line);
  if (name.size() == 9 && name.substr(0, 8) == "RAWLASER" && name[8] >= '1' && name[8] <= '4')
    return parseRawLaser(c, name, line);
  if (name == "PARAM") return parseParam(fields);
  const bool known = knownSkippedMessages().count(name) > 0;
  return SkippedLine{known ? SkippedLine::Kind::known : SkippedLine::Kind::unknown, std::string(name)};
}

void addRecord(LogContents& log, LineRecord&& record) {
  if (auto* odom = std::get_if<OdometryRecord>(&record)) {
    log.odometry.push_back(*odom);
  } else if (auto* laser = std::get_if<LaserRecord>(&record)) {
    log.lasers.push_back(std::move(*laser));
  } else if (auto* param = std::get_if<ParamRecord>(&record)) {
    log.params[param->name] = param->value;
  } else if (auto* skipped = std::get_if<SkippedLine>(&record)) {
    if (skipped->kind == SkippedLine::Kind::blank_or_comment) ++log.comment_lines;
    if (skipped->kind == SkippedLine::Kind::known) ++log.skipped_known[skipped->message];
    if (skipped->kind == SkippedLine::Kind::unknown) ++log.unknown_messages[skipped->message];
  } else {
    log.bad_lines.push_back(std::get<BadLine>(record));
  }
}

}  // namespace

Eigen::Isometry3d toIsometry(const Pose2& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(pose.x, pose.y, 0.0);
  T.linear() = Eigen::AngleAxisd(pose.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

std::optional<Eigen::Isometry3d> LaserRecord::T_robot_laser() const {
  if (!odom_laser || !odom_robot) return std::nullopt;
  return toIsometry(*odom_robot).inverse() * toIsometry(*odom_laser);
}

std::optional<Time> parseTimestamp(std::string_view text) {
  const auto dot = text.find('.');
  const std::string_view whole = text.substr(0, dot);
  const std::string_view fraction = dot == std::string_view::npos ? std::string_view{} : text.substr(dot + 1);
  if (whole.empty() || whole.size() > 10 || fraction.size() > 9) return std::nullopt;
  std::int64_t seconds = 0;
  auto [end, ec] = std::from_chars(whole.data(), whole.data() + whole.size(), seconds);
  if (ec != std::errc{} || end != whole.data() + whole.size() || seconds < 0) return std::nullopt;
  std::int64_t nanos = 0;
  for (std::size_t i = 0; i < 9; ++i) {
    const char digit = i < fraction.size() ? fraction[i] : '0';
    if (digit < '0' || digit > '9') return std::nullopt;
    nanos = nanos * 10 + (digit - '0');
  }
  // Ten digits reach 9999999999 s, past what int64 nanoseconds hold (year 2262).
  if (seconds > (std::numeric_limits<std::int64_t>::max() - nanos) / 1'000'000'000) return std::nullopt;
  return timeFromNanoseconds(seconds * 1'000'000'000 + nanos);
}

BeamGeometry guessBeamGeometry(std::size_t beam_count) {
  const double deg = kPi / 180.0;
  double fov = kPi;
  double resolution = 0.0;
  switch (beam_count) {
    case 180:
      fov = 179.0 * deg;
      resolution = deg;
      break;  // the 181st beam is dropped
    case 181: resolution = deg; break;
    case 360:
      fov = 179.5 * deg;
      resolution = 0.5 * deg;
      break;
    case 361: resolution = 0.5 * deg; break;
    case 400:
      fov = 99.75 * deg;
      resolution = 0.25 * deg;
      break;
    case 401:
      fov = 100.0 * deg;
      resolution = 0.25 * deg;
      break;
    default: resolution = beam_count > 1 ? kPi / static_cast<double>(beam_count - 1) : 0.0;
  }
  return BeamGeometry{-0.5 * fov, resolution};
}

LineRecord parseLine(std::string_view line, std::size_t line_number) {
  const std::vector<std::string_view> fields = splitFields(line);
  if (fields.empty() || fields[0].front() == '#') return SkippedLine{SkippedLine::Kind::blank_or_comment, {}};
  try {
    return parseFields(fields, line_number);
  } catch (const FieldError& e) {
    return BadLine{line_number, std::string(fields[0]) + ": " + e.reason};
  }
}

std::size_t LogContents::unknownCount() const {
  std::size_t n = 0;
  for (const auto& [name, count] : unknown_messages) n += count;
  return n;
}

std::size_t LogContents::laserCount(const std::string& message) const {
  return static_cast<std::size_t>(
      std::count_if(lasers.begin(), lasers.end(), [&](const LaserRecord& r) { return r.message == message; }));
}

LogContents readLog(const std::filesystem::path& path) {
  auto reader = detail::openLineReader(path);
  LogContents log;
  log.path = path;
  std::string line;
  while (reader->nextLine(line)) addRecord(log, parseLine(line, ++log.lines));
  if (const std::string why = reader->truncation(); !why.empty()) {
    log.truncated = true;
    log.bad_lines.push_back(BadLine{log.lines + 1, why});
  }
  return log;
}

LogContents parseLogText(std::string_view text, const std::filesystem::path& name) {
  LogContents log;
  log.path = name;
  while (!text.empty()) {
    const auto newline = text.find('\n');
    addRecord(log, parseLine(text.substr(0, newline), ++log.lines));
    text = newline == std::string_view::npos ? std::string_view{} : text.substr(newline + 1);
  }
  return log;
}

RetimeStats retimeInFileOrder(LogContents& log, std::size_t window_lines) {
  struct Line {
    std::size_t number;
    Time logged;
    Time* stamp;  // the replay stamp to write
  };
  std::vector<Line> lines;
  lines.reserve(log.odometry.size() + log.lasers.size());
  for (auto& r : log.odometry) lines.push_back({r.line, r.logged_stamp, &r.stamp});
  for (auto& r : log.lasers) lines.push_back({r.line, r.logged_stamp, &r.stamp});
  std::sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.number < b.number; });
  const std::size_t n = lines.size();
  // Prefix sums of the logged stamps in ns, relative to the first, in 128
  // bits: two stamps near 2^63 ns already overflow an int64 sum.
  __extension__ using Sum = __int128;
  const std::int64_t base = n ? toNanoseconds(lines.front().logged) : 0;
  std::vector<Sum> prefix(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + (toNanoseconds(lines[i].logged) - base);

  RetimeStats stats;
  stats.window_lines = window_lines;
  for (std::size_t i = 0, latest = 0; i < n; ++i) {
    if (lines[i].logged < lines[latest].logged)
      ++stats.reordered_lines;
    else
      latest = i;
  }
  if (window_lines == 0) return stats;
  stats.lines = n;
  std::optional<std::int64_t> previous_ns;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t half = std::min({window_lines, i, n - 1 - i});
    const std::size_t from = i - half, to = i + half + 1;
    std::int64_t mean_ns = base + static_cast<std::int64_t>((prefix[to] - prefix[from]) / static_cast<Sum>(to - from));
    constexpr std::int64_t kLatest = std::numeric_limits<std::int64_t>::max();
    if (previous_ns) mean_ns = std::max(mean_ns, *previous_ns > kLatest - 1000 ? kLatest : *previous_ns + 1000);
    previous_ns = mean_ns;
    const double shift_s = std::abs(static_cast<double>(mean_ns - toNanoseconds(lines[i].logged))) * 1e-9;
    stats.max_shift_s = std::max(stats.max_shift_s, shift_s);
    stats.shifted_over_50ms += shift_s > 0.05 ? 1 : 0;
    *lines[i].stamp = timeFromNanoseconds(mean_ns);
  }
  return stats;
}

}  // namespace tslam::hal::carmen
