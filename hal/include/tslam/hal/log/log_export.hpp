#pragma once
// A JSON channel of a field log as a CSV table, for spreadsheets and
// plotting tools: behind `tunnelslam log export --channel NAME`.
#include <cstdint>
#include <ostream>

#include "tslam/hal/log/mcap_reader.hpp"

namespace tslam::hal::log {

// Writes every message of `channel` (a "json" channel) in log-time order:
// columns `t` (log time in seconds, exact to the nanosecond), `sequence`,
// then every field flattened with dotted names (`angular_velocity_rad_s.x`,
// arrays by index: `position_ticks.0`), in order of first appearance; the
// `stamp` object is `t` and left out. JSON null (a NaN) is written as `nan`,
// a field a message lacks as an empty cell. Returns the row count. Throws
// LogError for a binary channel or a message that is not a JSON object
// (naming the message's sequence and time).
std::uint64_t writeChannelCsv(const McapReader& reader, const Channel& channel, std::ostream& out);

// Nanoseconds as seconds with all nine decimals ("12.000000005").
std::string exactSeconds(std::uint64_t ns);

}  // namespace tslam::hal::log
