#include "tslam/hal/devices/realsense_uvc.hpp"

#include <poll.h>

#include <cerrno>
#include <cstdio>

namespace tslam::hal::devices {

namespace {

void checkIntrinsics(const char* which, const CameraIntrinsics& k, const V4l2CaptureConfig& stream) {
  const std::string prefix = std::string("realsense: ") + which + " intrinsics ";
  if (k.fx <= 0 || k.fy <= 0)
    throw DeviceError(prefix + "have no focal length (set them from the camera's calibration, docs/hardware.md)");
  if (k.width != stream.width || k.height != stream.height)
    throw DeviceError(prefix + std::to_string(k.width) + "x" + std::to_string(k.height) + " for a " +
                      std::to_string(stream.width) + "x" + std::to_string(stream.height) + " stream");
  if (k.depth_scale_m <= 0) throw DeviceError(prefix + "without a positive depth scale");
}

// Waits until one of the nodes has a frame; false on timeout. A node in
// error counts as ready: its read() reports the disconnection.
bool waitEither(int fd_a, int fd_b, Duration timeout) {
  const Time deadline = SensorClock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - SensorClock::now());
    pollfd p[2] = {{fd_a, POLLIN, 0}, {fd_b, POLLIN, 0}};
    const int n = ::poll(p, 2, static_cast<int>(std::max<std::int64_t>(0, left.count())));
    if (n < 0 && errno == EINTR) continue;
    return n != 0;
  }
}

}  // namespace

RealsenseUvcCamera::RealsenseUvcCamera(RealsenseUvcConfig config)
    : config_(std::move(config)), depth_(config_.depth), colour_(config_.colour), pairing_(config_.pair_tolerance) {
  if (config_.depth.format != codec::uvc::PixelFormat::z16) throw DeviceError("realsense: the depth stream must be Z16");
  if (config_.colour.format == codec::uvc::PixelFormat::z16)
    throw DeviceError("realsense: the colour stream must be YUYV or RGB24");
  checkIntrinsics("depth", config_.depth_intrinsics, config_.depth);
  checkIntrinsics("colour", config_.colour_intrinsics, config_.colour);
}

void RealsenseUvcCamera::open() {
  depth_.open();
  try {
    colour_.open();
  } catch (const DeviceError&) {
    depth_.close();
    throw;
  }
  pairing_.clear();
  connected_ = true;
  disconnect_reason_.clear();
  opened_at_ = SensorClock::now();
}

void RealsenseUvcCamera::close() {
  depth_.close();
  colour_.close();
  connected_ = false;
  disconnect_reason_ = "closed";
}

void RealsenseUvcCamera::markDisconnected(std::string reason) {
  depth_.close();
  colour_.close();
  connected_ = false;
  disconnect_reason_ = std::move(reason);
}

bool RealsenseUvcCamera::reopen(std::string& reason) {
  const Time now = SensorClock::now();
  if (last_attempt_ && now - *last_attempt_ < config_.reconnect_interval) {
    reason = disconnect_reason_;
    return false;
  }
  last_attempt_ = now;
  try {
    open();
    ++stats_.reconnects;
    return true;
  } catch (const DeviceError& e) {
    disconnect_reason_ = e.what();
    reason = disconnect_reason_;
    return false;
  }
}

ReadResult<RgbdFrame> RealsenseUvcCamera::read(Duration timeout) {
  std::string reason;
  if (!connected_ && !reopen(reason)) return {ReadStatus::disconnected, std::nullopt, reason};
  const Time deadline = SensorClock::now() + timeout;
  for (;;) {
    for (V4l2Capture* capture : {&depth_, &colour_}) {
      std::optional<RgbdFrame> frame = take(*capture, reason);
      if (!reason.empty()) {
        markDisconnected(reason);
        return {ReadStatus::disconnected, std::nullopt, reason};
      }
      if (frame) return {ReadStatus::message, std::move(frame), ""};
    }
    const Time now = SensorClock::now();
    if (now >= deadline || !waitEither(depth_.fd(), colour_.fd(), deadline - now))
      return {ReadStatus::timeout, std::nullopt, health().reason};
  }
}

// One frame of `capture` if it has one ready, through the pairing: the
// RgbdFrame it completes, if any. Sets disconnect_reason if the node went away.
std::optional<RgbdFrame> RealsenseUvcCamera::take(V4l2Capture& capture, std::string& disconnect_reason) {
  ReadResult<V4l2Frame> got = capture.read(Duration::zero());
  if (got.status == ReadStatus::disconnected) disconnect_reason = got.reason;
  if (got.status != ReadStatus::message) return std::nullopt;
  const V4l2Frame& raw = *got.message;
  std::optional<DepthColourPair> pair;
  if (&capture == &depth_) {
    ++stats_.depth_frames;
    auto depth = codec::uvc::decodeZ16(raw.bytes, raw.layout);
    if (!depth) {
      ++stats_.decode_errors;
      last_error_ = capture.device() + ": " + depth.error();
      return std::nullopt;
    }
    pair = pairing_.addDepth({raw.stamp, std::move(depth.value())});
  } else {
    ++stats_.colour_frames;
    auto rgb = codec::uvc::decodeColour(config_.colour.format, raw.bytes, raw.layout);
    if (!rgb) {
      ++stats_.decode_errors;
      last_error_ = capture.device() + ": " + rgb.error();
      return std::nullopt;
    }
    pair = pairing_.addColour({raw.stamp, std::move(rgb.value())});
  }
  if (!pair) return std::nullopt;
  return toFrame(std::move(*pair));
}

std::optional<RgbdFrame> RealsenseUvcCamera::toFrame(DepthColourPair pair) {
  // The frame is the colour image's: depth is registered to it.
  if (last_stamp_ && pair.colour.stamp <= *last_stamp_) {
    ++stats_.out_of_order;
    return std::nullopt;
  }
  auto aligned = codec::uvc::alignDepthToColour(pair.depth.depth, config_.depth_intrinsics, config_.colour_intrinsics,
                                                config_.T_colour_depth);
  if (!aligned) {
    ++stats_.decode_errors;
    last_error_ = aligned.error();
    return std::nullopt;
  }
  RgbdFrame frame;
  frame.stamp = pair.colour.stamp;
  frame.intrinsics = config_.colour_intrinsics;
  frame.rgb = std::move(pair.colour.rgb);
  frame.depth = std::move(aligned.value());
  last_stamp_ = frame.stamp;
  // Stale means no paired frame: one stream alone delivers nothing.
  last_arrival_ = SensorClock::now();
  ++stats_.frames;
  return frame;
}

RealsenseUvcStats RealsenseUvcCamera::stats() const {
  RealsenseUvcStats s = stats_;
  s.unpaired = pairing_.unpaired();
  s.lost = depth_.lostFrames() + colour_.lostFrames();
  return s;
}

Health RealsenseUvcCamera::health() const {
  Health h;
  const RealsenseUvcStats s = stats();
  h.messages = s.frames;
  h.last_data = last_stamp_;
  h.garbage = s.decode_errors;
  if (!connected_) {
    h.state = HealthState::disconnected;
    h.reason = disconnect_reason_;
    return h;
  }
  const Duration silence = SensorClock::now() - std::max(last_arrival_.value_or(opened_at_), opened_at_);
  if (silence > config_.stale_timeout) {
    char text[64];
    std::snprintf(text, sizeof text, "no paired depth+colour frame for %.2f s", toSeconds(silence));
    h.state = HealthState::stale;
    h.reason = text;
    if (!last_error_.empty()) h.reason += " (last bad frame: " + last_error_ + ")";
  } else {
    h.state = HealthState::ok;
  }
  return h;
}

}  // namespace tslam::hal::devices
