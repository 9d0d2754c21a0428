#include "tslam/hal/codec/uvc_formats.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace tslam::hal::codec::uvc {

std::uint32_t fourcc(PixelFormat format) noexcept {
  switch (format) {
    case PixelFormat::z16: return V4L2_PIX_FMT_Z16;
    case PixelFormat::yuyv: return V4L2_PIX_FMT_YUYV;
    case PixelFormat::rgb24: return V4L2_PIX_FMT_RGB24;
  }
  return 0;
}

std::string fourccText(std::uint32_t code) {
  std::string text(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<char>((code >> (8 * i)) & 0xFFu);
    text[static_cast<std::size_t>(i)] = (c >= 32 && c < 127) ? c : '?';
  }
  return text;
}

std::size_t bytesPerPixel(PixelFormat format) noexcept { return format == PixelFormat::rgb24 ? 3 : 2; }

namespace {

// Why `bytes` cannot hold an image of `layout` in `format`, or "".
std::string layoutError(std::span<const std::uint8_t> bytes, const ImageLayout& layout, PixelFormat format) {
  const std::string name = fourccText(fourcc(format));
  if (layout.width <= 0 || layout.height <= 0)
    return name + ": image size " + std::to_string(layout.width) + "x" + std::to_string(layout.height);
  const std::size_t row_bytes = static_cast<std::size_t>(layout.width) * bytesPerPixel(format);
  if (layout.bytes_per_line < row_bytes)
    return name + ": bytes per line " + std::to_string(layout.bytes_per_line) + " < " + std::to_string(row_bytes) +
           " for width " + std::to_string(layout.width);
  // The last row need not carry its padding.
  const std::size_t needed = layout.bytes_per_line * static_cast<std::size_t>(layout.height - 1) + row_bytes;
  if (bytes.size() < needed)
    return name + ": truncated buffer, " + std::to_string(bytes.size()) + " bytes for a " +
           std::to_string(layout.width) + "x" + std::to_string(layout.height) + " image needing " +
           std::to_string(needed);
  return {};
}

std::uint8_t clampByte(int value) noexcept { return static_cast<std::uint8_t>(std::clamp(value, 0, 255)); }

// BT.601 limited range (Y 16..235, U/V 16..240) to RGB in integer arithmetic.
void yuvToRgb(int y, int u, int v, std::uint8_t* rgb) noexcept {
  const int c = 298 * (y - 16);
  const int d = u - 128;
  const int e = v - 128;
  rgb[0] = clampByte((c + 409 * e + 128) >> 8);
  rgb[1] = clampByte((c - 100 * d - 208 * e + 128) >> 8);
  rgb[2] = clampByte((c + 516 * d + 128) >> 8);
}

}  // namespace

Decoded<std::vector<std::uint16_t>> decodeZ16(std::span<const std::uint8_t> bytes, const ImageLayout& layout) {
  if (std::string error = layoutError(bytes, layout, PixelFormat::z16); !error.empty())
    return Decoded<std::vector<std::uint16_t>>::failure(error);
  const auto w = static_cast<std::size_t>(layout.width);
  std::vector<std::uint16_t> depth(w * static_cast<std::size_t>(layout.height));
  for (std::size_t row = 0; row < static_cast<std::size_t>(layout.height); ++row) {
    const std::uint8_t* in = bytes.data() + row * layout.bytes_per_line;
    for (std::size_t col = 0; col < w; ++col)
      depth[row * w + col] = static_cast<std::uint16_t>(in[2 * col] | (in[2 * col + 1] << 8));
  }
  return Decoded<std::vector<std::uint16_t>>::success(std::move(depth));
}

Decoded<std::vector<std::uint8_t>> decodeYuyvToRgb8(std::span<const std::uint8_t> bytes, const ImageLayout& layout) {
  using Result = Decoded<std::vector<std::uint8_t>>;
  if (std::string error = layoutError(bytes, layout, PixelFormat::yuyv); !error.empty()) return Result::failure(error);
  if (layout.width % 2 != 0) return Result::failure("YUYV: odd width " + std::to_string(layout.width));
  const auto w = static_cast<std::size_t>(layout.width);
  std::vector<std::uint8_t> rgb(3 * w * static_cast<std::size_t>(layout.height));
  for (std::size_t row = 0; row < static_cast<std::size_t>(layout.height); ++row) {
    const std::uint8_t* in = bytes.data() + row * layout.bytes_per_line;
    std::uint8_t* out = rgb.data() + 3 * w * row;
    for (std::size_t pair = 0; pair < w / 2; ++pair, in += 4, out += 6) {
      yuvToRgb(in[0], in[1], in[3], out);
      yuvToRgb(in[2], in[1], in[3], out + 3);
    }
  }
  return Result::success(std::move(rgb));
}

Decoded<std::vector<std::uint8_t>> decodeRgb24(std::span<const std::uint8_t> bytes, const ImageLayout& layout) {
  using Result = Decoded<std::vector<std::uint8_t>>;
  if (std::string error = layoutError(bytes, layout, PixelFormat::rgb24); !error.empty()) return Result::failure(error);
  const std::size_t row_bytes = 3 * static_cast<std::size_t>(layout.width);
  std::vector<std::uint8_t> rgb(row_bytes * static_cast<std::size_t>(layout.height));
  for (std::size_t row = 0; row < static_cast<std::size_t>(layout.height); ++row)
    std::copy_n(bytes.data() + row * layout.bytes_per_line, row_bytes, rgb.data() + row * row_bytes);
  return Result::success(std::move(rgb));
}

Decoded<std::vector<std::uint8_t>> decodeColour(PixelFormat format, std::span<const std::uint8_t> bytes,
                                                const ImageLayout& layout) {
  if (format == PixelFormat::yuyv) return decodeYuyvToRgb8(bytes, layout);
  if (format == PixelFormat::rgb24) return decodeRgb24(bytes, layout);
  return Decoded<std::vector<std::uint8_t>>::failure("Z16 is not a colour format");
}

Decoded<std::vector<std::uint16_t>> alignDepthToColour(const std::vector<std::uint16_t>& depth,
                                                       const CameraIntrinsics& d, const CameraIntrinsics& c,
                                                       const Eigen::Isometry3d& T_colour_depth) {
  using Result = Decoded<std::vector<std::uint16_t>>;
  const auto depth_pixels = static_cast<std::size_t>(std::max(d.width, 0)) * static_cast<std::size_t>(std::max(d.height, 0));
  if (depth_pixels == 0 || depth.size() != depth_pixels)
    return Result::failure("depth image of " + std::to_string(depth.size()) + " values for depth intrinsics " +
                           std::to_string(d.width) + "x" + std::to_string(d.height));
  if (c.width <= 0 || c.height <= 0 || d.fx <= 0 || d.fy <= 0 || c.fx <= 0 || c.fy <= 0)
    return Result::failure("colour or depth intrinsics without a size or focal length");
  std::vector<std::uint16_t> aligned(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height), 0);
  // Output values are in the colour intrinsics' depth units: the range
  // changes with the transform, so each value goes through metres.
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      const std::uint16_t units = depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(d.width) + static_cast<std::size_t>(u)];
      if (units == 0) continue;
      const double z_m = units * d.depth_scale_m;
      const Eigen::Vector3d p_depth((u - d.cx) / d.fx * z_m, (v - d.cy) / d.fy * z_m, z_m);
      const Eigen::Vector3d p_colour = T_colour_depth * p_depth;
      if (p_colour.z() <= 0) continue;
      const long uc = std::lround(c.fx * p_colour.x() / p_colour.z() + c.cx);
      const long vc = std::lround(c.fy * p_colour.y() / p_colour.z() + c.cy);
      if (uc < 0 || vc < 0 || uc >= c.width || vc >= c.height) continue;
      const double out_units = std::round(p_colour.z() / c.depth_scale_m);
      if (out_units < 1 || out_units > 65535) continue;
      std::uint16_t& cell = aligned[static_cast<std::size_t>(vc) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(uc)];
      const auto value = static_cast<std::uint16_t>(out_units);
      if (cell == 0 || value < cell) cell = value;
    }
  }
  return Result::success(std::move(aligned));
}

}  // namespace tslam::hal::codec::uvc
