#include "tslam/hal/devices/tum_rgbd.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

namespace tslam::hal::devices {

namespace {

struct ListEntry {
  std::int64_t stamp_ns;
  std::filesystem::path file;
};

// "1305031102.175304" to nanoseconds, exactly (a double would round them).
std::optional<std::int64_t> parseStamp(const std::string& text) {
  const std::size_t dot = text.find('.');
  const std::string whole = text.substr(0, dot), fraction = dot == std::string::npos ? "" : text.substr(dot + 1);
  const auto digits = [](const std::string& t) { return std::all_of(t.begin(), t.end(), ::isdigit); };
  if (whole.empty() || whole.size() > 10 || fraction.size() > 9 || !digits(whole) || !digits(fraction))
    return std::nullopt;
  return std::stoll(whole) * 1'000'000'000LL +
         (fraction.empty() ? 0 : std::stoll(fraction + std::string(9 - fraction.size(), '0')));
}

std::vector<ListEntry> readList(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw DeviceError("tum: cannot open " + path.string());
  std::vector<ListEntry> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    std::istringstream fields(line);
    std::string stamp, file;
    fields >> stamp >> file;
    const std::optional<std::int64_t> stamp_ns = parseStamp(stamp);
    if (!stamp_ns || file.empty())
      throw DeviceError("tum: " + path.string() + ":" + std::to_string(number) +
                        ": expected '<timestamp> <file>', got '" + line + "'");
    entries.push_back({*stamp_ns, file});
  }
  if (entries.empty()) throw DeviceError("tum: " + path.string() + " lists no images");
  return entries;
}

}  // namespace

std::vector<TumFramePair> associateTumSequence(const TumRgbdConfig& config) {
  const std::vector<ListEntry> rgb = readList(config.folder / "rgb.txt");
  std::vector<ListEntry> depth = readList(config.folder / "depth.txt");
  std::sort(depth.begin(), depth.end(), [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  const auto max_difference_ns = static_cast<std::int64_t>(std::llround(config.max_time_difference_s * 1e9));
  std::vector<bool> used(depth.size(), false);
  std::vector<TumFramePair> pairs;
  for (const ListEntry& c : rgb) {
    // Nearest unused depth image.
    auto it = std::lower_bound(depth.begin(), depth.end(), c.stamp_ns,
                               [](const ListEntry& d, std::int64_t t) { return d.stamp_ns < t; });
    std::optional<std::size_t> best;
    for (auto candidate : {it, it == depth.begin() ? depth.end() : std::prev(it)}) {
      if (candidate == depth.end()) continue;
      const auto k = static_cast<std::size_t>(candidate - depth.begin());
      if (used[k] || std::llabs(candidate->stamp_ns - c.stamp_ns) > max_difference_ns) continue;
      if (!best || std::llabs(candidate->stamp_ns - c.stamp_ns) < std::llabs(depth[*best].stamp_ns - c.stamp_ns))
        best = k;
    }
    if (!best) continue;
    used[*best] = true;
    pairs.push_back({c.stamp_ns, c.file, depth[*best].file});
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  return pairs;
}

void TumRgbdSequence::open() {
  if (!(config_.depth_factor > 0)) throw DeviceError("tum: depth_factor must be positive");
  pairs_ = associateTumSequence(config_);
  if (pairs_.empty())
    throw DeviceError("tum: " + config_.folder.string() + ": no colour image has a depth image within " +
                      std::to_string(config_.max_time_difference_s) + " s");
  next_ = 0;
  opened_ = true;
  wall_start_.reset();
}

std::optional<RgbdFrame> TumRgbdSequence::load(const TumFramePair& pair) {
  const cv::Mat bgr = cv::imread((config_.folder / pair.rgb).string(), cv::IMREAD_COLOR);
  const cv::Mat depth = cv::imread((config_.folder / pair.depth).string(), cv::IMREAD_ANYDEPTH);
  const auto fail = [&](const std::filesystem::path& file, const std::string& why) {
    ++garbage_;
    last_error_ = (config_.folder / file).string() + ": " + why;
    return std::nullopt;
  };
  if (bgr.empty()) return fail(pair.rgb, "not a readable image");
  if (depth.empty()) return fail(pair.depth, "not a readable image");
  if (depth.type() != CV_16UC1) return fail(pair.depth, "not a 16-bit single-channel depth image");
  if (depth.size() != bgr.size()) return fail(pair.depth, "size differs from " + pair.rgb.string());
  RgbdFrame frame;
  frame.stamp = timeFromNanoseconds(pair.stamp_ns);
  frame.intrinsics = {bgr.cols, bgr.rows, config_.fx, config_.fy, config_.cx, config_.cy, 1.0 / config_.depth_factor};
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  frame.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  frame.depth.resize(depth.total());
  for (int r = 0; r < depth.rows; ++r)
    std::copy_n(depth.ptr<std::uint16_t>(r), depth.cols,
                frame.depth.begin() + static_cast<std::ptrdiff_t>(r) * depth.cols);
  return frame;
}

ReadResult<RgbdFrame> TumRgbdSequence::read(Duration timeout) {
  if (!opened_) return {ReadStatus::disconnected, std::nullopt, "not open"};
  while (next_ < pairs_.size()) {
    const TumFramePair& pair = pairs_[next_];
    if (config_.paced) {
      const Time now = SensorClock::now();
      const Duration since_first{pair.stamp_ns - pairs_.front().stamp_ns};
      if (!wall_start_) wall_start_ = now - since_first;
      const Time due = *wall_start_ + since_first;
      if (due > now + timeout) {
        std::this_thread::sleep_for(timeout);
        return {ReadStatus::timeout, std::nullopt, ""};
      }
      if (due > now) std::this_thread::sleep_for(due - now);
    }
    ++next_;
    if (std::optional<RgbdFrame> frame = load(pair)) {
      ++delivered_;
      last_data_ = frame->stamp;
      return {ReadStatus::message, std::move(frame), ""};
    }
  }
  return {ReadStatus::end_of_stream, std::nullopt, "end of " + config_.folder.string()};
}

Health TumRgbdSequence::health() const {
  Health h;
  h.messages = delivered_;
  h.garbage = garbage_;
  h.last_data = last_data_;
  h.state = opened_ ? HealthState::ok : HealthState::disconnected;
  h.reason = opened_ ? last_error_ : "not open";
  return h;
}

}  // namespace tslam::hal::devices
