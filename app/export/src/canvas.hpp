#pragma once
// One drawing, two outputs: plots draw on a Canvas in pixel coordinates
// (origin top-left, y down) and are drawn once on an SvgCanvas and once on a
// RasterCanvas (OpenCV), so the SVG and the PNG show the same thing.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace tslam::app::exports {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};
using Vec2 = Eigen::Vector2d;
enum class Anchor { start, middle, end };

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void line(const Vec2& a, const Vec2& b, Rgb colour, double width, bool dashed = false) = 0;
  virtual void polyline(const std::vector<Vec2>& points, Rgb colour, double width) = 0;
  virtual void polygon(const std::vector<Vec2>& points, Rgb fill, Rgb stroke) = 0;
  virtual void circle(const Vec2& centre, double radius, Rgb fill, Rgb stroke) = 0;
  virtual void rect(const Vec2& corner, const Vec2& size, Rgb fill) = 0;
  // `at` is the baseline point; size_px the font's height.
  virtual void text(const Vec2& at, const std::string& text, double size_px, Rgb colour, Anchor anchor) = 0;
  // A raster picture (BGR) placed at `corner`, one image pixel per canvas pixel.
  virtual void image(const cv::Mat& bgr, const Vec2& corner) = 0;
};

class SvgCanvas final : public Canvas {
 public:
  SvgCanvas(int width, int height, const std::string& title);
  void line(const Vec2& a, const Vec2& b, Rgb colour, double width, bool dashed) override;
  void polyline(const std::vector<Vec2>& points, Rgb colour, double width) override;
  void polygon(const std::vector<Vec2>& points, Rgb fill, Rgb stroke) override;
  void circle(const Vec2& centre, double radius, Rgb fill, Rgb stroke) override;
  void rect(const Vec2& corner, const Vec2& size, Rgb fill) override;
  void text(const Vec2& at, const std::string& text, double size_px, Rgb colour, Anchor anchor) override;
  void image(const cv::Mat& bgr, const Vec2& corner) override;
  // The complete document (no XML declaration, so it can be inlined in HTML).
  std::string document() const;

 private:
  int width_, height_;
  std::string title_;
  std::ostringstream body_;
};

class RasterCanvas final : public Canvas {
 public:
  RasterCanvas(int width, int height);
  void line(const Vec2& a, const Vec2& b, Rgb colour, double width, bool dashed) override;
  void polyline(const std::vector<Vec2>& points, Rgb colour, double width) override;
  void polygon(const std::vector<Vec2>& points, Rgb fill, Rgb stroke) override;
  void circle(const Vec2& centre, double radius, Rgb fill, Rgb stroke) override;
  void rect(const Vec2& corner, const Vec2& size, Rgb fill) override;
  void text(const Vec2& at, const std::string& text, double size_px, Rgb colour, Anchor anchor) override;
  void image(const cv::Mat& bgr, const Vec2& corner) override;
  const cv::Mat& bgr() const noexcept { return image_; }

 private:
  cv::Mat image_;
};

std::string base64(const std::vector<std::uint8_t>& bytes);
// PNG bytes of a BGR picture; throws ExportError if encoding fails.
std::vector<std::uint8_t> encodePng(const cv::Mat& bgr);
std::string escapeXml(const std::string& text);
// Writes a text file; throws ExportError naming it on failure.
void writeText(const std::filesystem::path& path, const std::string& text);
void writePng(const std::filesystem::path& path, const cv::Mat& bgr);

}  // namespace tslam::app::exports
