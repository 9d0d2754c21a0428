#pragma once
// Replay of a CARMEN log as a MessageSource: wheel odometry (OdometryPose) and
// one laser's scans (LidarScan, planar: z = 0 in the laser frame), merged in
// stamp order: by default the stamps re-estimated in file order
// (retimeInFileOrder), which is the logged order on a log stamped steadily. The laser's mounting is given by
// T_robot_laser().
#include <filesystem>
#include <map>
#include <optional>

#include "tslam/hal/carmen/carmen_log.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::carmen {

struct CarmenSourceConfig {
  // The laser that becomes the "lidar" stream (front: FLASER, ROBOTLASER1, RAWLASER1).
  LaserSlot laser = LaserSlot::front;
  // Where the odometry poses come from: `automatic` takes ODOM lines when the
  // log has any, else the robot pose embedded in the chosen laser's lines
  // (FLASER odom_x/y/theta, ROBOTLASER robot_pose), which is the odometry at
  // the scan's own time.
  enum class Odometry : std::uint8_t { automatic, odom_lines, laser_lines } odometry = Odometry::automatic;
  // A reading at the scan's own maximum range is "no return" (nothing seen),
  // not a point: ROBOTLASER/RAWLASER lines state that maximum; FLASER/RLASER
  // lines do not, and CarmenSource takes the log's largest reading of that
  // laser for it (a SICK LMS set to 50 m writes 50.00 for nothing seen; the
  // 80 m setting writes 81.83 or 81.91). Readings at or beyond this bound are
  // no return whatever the line says (a SICK LMS reaches 80 m at most).
  double no_return_range_m = 80.0;
  // Readings at or below this are dropped (0 = no echo on some lasers).
  double min_range_m = 0.0;
  // Lines on either side whose logged stamps are averaged into a line's
  // replay stamp (retimeInFileOrder; about 3 s of an intel-like log). 0
  // replays at the logged stamps.
  std::size_t retime_window_lines = 25;
};

// The range at and beyond which a reading of this line is no return: the
// line's maximum_range (or the one CarmenSource filled in), at most
// config.no_return_range_m.
double noReturnRange(const LaserRecord& record, const CarmenSourceConfig& config);
// Whether a reading is no return (within 1 mm of noReturnRange: logs write
// ranges with 2-3 decimals, and the float reading of "50.00" is not exactly 50).
bool isNoReturn(double range_m, double no_return_range_m);

// One scan line as a planar cloud in the laser frame, without the readings
// that are not returns. Intensity is the remission when the line has one.
LidarScan toLidarScan(const LaserRecord& record, const CarmenSourceConfig& config);

// Lines that do not state their maximum range (FLASER/RLASER) get their
// laser's largest reading in the log as max_range_m: on a real log that value
// is the no-return one, written thousands of times (intel: 81.83, 68,313
// readings). Returns each laser's filled-in maximum.
std::map<LaserSlot, double> fillMaximumRangeFromLog(LogContents& log);
OdometryPose toOdometryPose(const OdometryRecord& record);
// From the robot pose embedded in a laser line; nullopt if it has none.
std::optional<OdometryPose> toOdometryPose(const LaserRecord& record);

class CarmenSource final : public MessageSource {
 public:
  // Reads the whole log (a few tens of MB at most); throws CarmenLogError if
  // it cannot be read at all. Bad lines are counted in log().bad_lines.
  explicit CarmenSource(const std::filesystem::path& log_path, CarmenSourceConfig config = {});
  explicit CarmenSource(LogContents log, CarmenSourceConfig config = {});

  std::optional<SensorMessage> next() override;
  std::vector<StreamHealth> health() const override;

  // The chosen laser's mounting: from the first line carrying both laser and
  // robot pose, else PARAM robot_frontlaser_offset / robot_rearlaser_offset
  // (rear laser turned by pi), else identity.
  const Eigen::Isometry3d& T_robot_laser() const noexcept { return T_robot_laser_; }
  // Scan lines of the chosen laser whose own laser/robot poses disagree with
  // T_robot_laser() by more than 1 cm or 0.5 deg (a corrected log, not a raw one).
  std::size_t extrinsicMismatches() const noexcept { return extrinsic_mismatches_; }
  // Lines logged with a stamp earlier than a line before them.
  std::size_t reorderedLines() const noexcept { return retiming_.reordered_lines; }
  // How the replay stamps were made from the logged ones.
  const RetimeStats& retiming() const noexcept { return retiming_; }

  const LogContents& log() const noexcept { return log_; }
  // Readings of the chosen laser dropped as no return (at the scan's maximum
  // range, see CarmenSourceConfig::no_return_range_m), of all its readings.
  std::size_t noReturnReadings() const noexcept { return no_return_readings_; }
  std::size_t laserReadings() const noexcept { return laser_readings_; }
  // The chosen laser's maximum taken from the log (FLASER/RLASER lines), if any.
  std::optional<double> maximumRangeFromLog() const noexcept { return maximum_from_log_m_; }
  std::size_t scanCount() const noexcept { return scans_; }
  std::size_t odometryCount() const noexcept { return odometry_; }
  bool odometryFromLaserLines() const noexcept { return odometry_from_laser_; }

 private:
  enum class Kind : std::uint8_t { odometry_line, laser_odometry, laser_scan };
  struct Event {
    Time stamp;
    Kind kind = Kind::odometry_line;
    std::size_t index = 0;
  };
  void buildEvents();
  void chooseExtrinsic();
  SensorMessage messageOf(const Event& event) const;

  LogContents log_;
  CarmenSourceConfig config_;
  Eigen::Isometry3d T_robot_laser_ = Eigen::Isometry3d::Identity();
  std::vector<Event> events_;
  std::size_t cursor_ = 0;
  std::size_t scans_ = 0, odometry_ = 0;
  std::size_t delivered_scans_ = 0, delivered_odometry_ = 0;
  std::optional<Time> last_scan_, last_odometry_;
  std::size_t extrinsic_mismatches_ = 0;
  std::size_t no_return_readings_ = 0, laser_readings_ = 0;
  std::optional<double> maximum_from_log_m_;
  RetimeStats retiming_;
  bool odometry_from_laser_ = false;
};

}  // namespace tslam::hal::carmen
