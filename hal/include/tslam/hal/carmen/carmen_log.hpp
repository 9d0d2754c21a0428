#pragma once
// CARMEN log files (.clf, plain or bzip2-compressed): the text format of the
// classic laser-SLAM benchmark logs (Radish, the Freiburg SLAM evaluation).
// One message per line: `NAME fields... ipc_timestamp ipc_hostname
// logger_timestamp`. Parsing is pure (a line in, a record or a reason out) so
// tests feed real lines through the same code that reads a log.
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tslam/hal/time.hpp"

namespace tslam::hal::carmen {

// A planar pose (x, y in metres, theta in radians) as CARMEN writes it.
struct Pose2 {
  double x = 0.0, y = 0.0, theta = 0.0;
};
Eigen::Isometry3d toIsometry(const Pose2& pose);

// ODOM x y theta tv rv accel: the base's integrated pose and its velocities.
struct OdometryRecord {
  Time stamp{};         // ipc timestamp, or its estimate after retimeInFileOrder
  Time logged_stamp{};  // ipc timestamp as written in the log
  Pose2 odom_robot;
  double tv_m_s = 0.0, rv_rad_s = 0.0, accel_m_s2 = 0.0;
  std::size_t line = 0;
};

// Which laser a scan line belongs to. FLASER, ROBOTLASER1 and RAWLASER1 are
// the front laser; RLASER, ROBOTLASER2 and RAWLASER2 the rear one.
enum class LaserSlot : std::uint8_t { front = 1, rear = 2, third = 3, fourth = 4 };

// FLASER / RLASER / ROBOTLASER1-2 / RAWLASER1-4: one planar scan. Beam i
// points at start_angle + i * angular_resolution in the laser frame (x ahead,
// counter-clockwise positive).
struct LaserRecord {
  std::string message;  // "FLASER", "ROBOTLASER1", ...
  LaserSlot slot = LaserSlot::front;
  Time stamp{};         // ipc timestamp, or its estimate after retimeInFileOrder
  Time logged_stamp{};  // ipc timestamp as written in the log
  double start_angle_rad = 0.0;
  double angular_resolution_rad = 0.0;
  std::optional<double> max_range_m;  // given by ROBOTLASER/RAWLASER lines (FLASER: see fillMaximumRangeFromLog)
  std::vector<float> ranges_m;
  std::vector<float> remissions;  // empty or one per range
  // The laser's and the robot's pose in the odometry (or corrected) frame;
  // RAWLASER lines carry neither.
  std::optional<Pose2> odom_laser;
  std::optional<Pose2> odom_robot;
  std::optional<Eigen::Vector2d> velocity;  // tv, rv (ROBOTLASER only)
  std::size_t line = 0;
  // T_robot_laser from the two poses, when the line has both.
  std::optional<Eigen::Isometry3d> T_robot_laser() const;
};

// PARAM name value.
struct ParamRecord {
  std::string name;
  std::string value;
};

// A line that carries nothing to replay: a comment, a blank line, a known
// message type we do not use (SYNC, TRUEPOS, GPS...), or an unknown one.
struct SkippedLine {
  enum class Kind : std::uint8_t { blank_or_comment, known, unknown } kind = Kind::known;
  std::string message;  // first token
};

struct BadLine {
  std::size_t line = 0;
  std::string reason;  // "FLASER: range 17 is 'x.5': not a number"
};

using LineRecord = std::variant<OdometryRecord, LaserRecord, ParamRecord, SkippedLine, BadLine>;

// Parses one log line (without its newline; a trailing '\r' is ignored).
LineRecord parseLine(std::string_view line, std::size_t line_number);

// Seconds with up to nine decimals ("976052857.337530") to exact nanoseconds;
// nullopt if the text is not a plain non-negative decimal number, or is
// later than int64 nanoseconds reach (9223372036.854775807 s).
std::optional<Time> parseTimestamp(std::string_view text);

// The beam geometry CARMEN assumes for FLASER/RLASER lines, which give only
// the beam count (a SICK LMS: 180/181 beams at 1 deg, 360/361 at 0.5 deg,
// 400/401 at 0.25 deg; otherwise 180 deg spread evenly).
struct BeamGeometry {
  double start_angle_rad = 0.0;
  double angular_resolution_rad = 0.0;
};
BeamGeometry guessBeamGeometry(std::size_t beam_count);

// Everything read from one log, in file order.
struct LogContents {
  std::filesystem::path path;
  std::vector<OdometryRecord> odometry;
  std::vector<LaserRecord> lasers;
  std::map<std::string, std::string> params;
  std::size_t lines = 0;
  std::size_t comment_lines = 0;                        // '#' and blank lines
  std::map<std::string, std::size_t> skipped_known;     // by message name
  std::map<std::string, std::size_t> unknown_messages;  // by message name
  std::vector<BadLine> bad_lines;
  bool truncated = false;  // the compressed stream ended early (reported in bad_lines too)

  std::size_t unknownCount() const;
  std::size_t laserCount(const std::string& message) const;
};

// Thrown when a log cannot be read at all (missing file, not bzip2 although
// compressed, I/O error). Bad lines are never thrown: they are counted.
class CarmenLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a .clf file, plain or bzip2-compressed (detected by its magic bytes,
// not its name).
LogContents readLog(const std::filesystem::path& path);
// The same from text already in memory; `name` stands for the file in reports.
LogContents parseLogText(std::string_view text, const std::filesystem::path& name);

// What retimeInFileOrder changed.
struct RetimeStats {
  std::size_t window_lines = 0;
  std::size_t reordered_lines = 0;    // logged earlier than a line before them (counted at window 0 too)
  std::size_t lines = 0;              // ODOM and laser lines retimed
  std::size_t shifted_over_50ms = 0;  // lines whose stamp moved by more than 50 ms
  double max_shift_s = 0.0;
};

// A CARMEN logger stamps a line when the message reaches it, and some logs
// are written in bursts: intel has five scans within 4 ms, then up to 1.15 s
// of nothing, some of them out of order, while the odometry in the same lines
// advances evenly. The lines are in acquisition order; their stamps are not
// acquisition times, and a filter fed "0.3 m in 1 ms" sees 300 m/s. This
// replaces each ODOM and laser line's `stamp` by the mean of the logged stamps
// of the lines around it in file order (window_lines before and after, fewer
// at the ends so the window stays centred), made strictly increasing
// (1 us apart at least), always from `logged_stamp`, which keeps what the log
// says. On a log stamped at a steady rate the mean is the stamp itself. 0
// changes nothing.
RetimeStats retimeInFileOrder(LogContents& log, std::size_t window_lines);

}  // namespace tslam::hal::carmen
