#pragma once
// The pixel formats a RealSense D4xx streams over the kernel's UVC driver
// (V4L2), decoded into the buffers of an RgbdFrame: Z16 depth (16-bit
// little-endian units of depth_scale_m), YUYV 4:2:2 and RGB24 colour. Each
// row of a V4L2 buffer is bytes_per_line long (padding allowed), so every
// decoder takes the negotiated layout. Pure functions: a buffer shorter than
// its layout, or a layout that cannot hold a row, is a Decoded failure.
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tslam/hal/codec/decode_result.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::hal::codec::uvc {

enum class PixelFormat : std::uint8_t { z16, yuyv, rgb24 };

// The V4L2 fourcc of a format (V4L2_PIX_FMT_Z16, _YUYV, _RGB24).
std::uint32_t fourcc(PixelFormat format) noexcept;
// "Z16 ", "YUYV", "RGB3": a fourcc as its four characters.
std::string fourccText(std::uint32_t fourcc);
// Bytes of one pixel in the buffer (Z16 2, YUYV 2, RGB24 3).
std::size_t bytesPerPixel(PixelFormat format) noexcept;

struct ImageLayout {
  int width = 0;
  int height = 0;
  std::size_t bytes_per_line = 0;  // V4L2 bytesperline: row pitch, >= width * bytesPerPixel
};

// Z16 -> depth units, row-major, width * height values.
Decoded<std::vector<std::uint16_t>> decodeZ16(std::span<const std::uint8_t> bytes, const ImageLayout& layout);
// YUYV (Y0 U Y1 V per two pixels, BT.601 limited range, as UVC cameras send
// it) -> RGB8. The width must be even.
Decoded<std::vector<std::uint8_t>> decodeYuyvToRgb8(std::span<const std::uint8_t> bytes, const ImageLayout& layout);
// RGB24 -> RGB8 with the row padding removed.
Decoded<std::vector<std::uint8_t>> decodeRgb24(std::span<const std::uint8_t> bytes, const ImageLayout& layout);
// The colour decoder for `format` (yuyv or rgb24); z16 is a failure.
Decoded<std::vector<std::uint8_t>> decodeColour(PixelFormat format, std::span<const std::uint8_t> bytes,
                                                const ImageLayout& layout);

// Depth registered to the colour camera: each depth pixel is back-projected
// with the depth intrinsics, moved by T_colour_depth (the depth camera's
// pose in the colour camera's frame) and projected with the colour
// intrinsics; where several land on one colour pixel the nearest wins; colour
// pixels nothing lands on are 0 (no return). Intrinsics without a size that
// matches `depth` are a failure.
Decoded<std::vector<std::uint16_t>> alignDepthToColour(const std::vector<std::uint16_t>& depth,
                                                       const CameraIntrinsics& depth_intrinsics,
                                                       const CameraIntrinsics& colour_intrinsics,
                                                       const Eigen::Isometry3d& T_colour_depth);

}  // namespace tslam::hal::codec::uvc
