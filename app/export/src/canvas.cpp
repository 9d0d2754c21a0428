#include "canvas.hpp"

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tslam/app/export/run_folder.hpp"

namespace tslam::app::exports {

namespace {

std::string css(Rgb c) {
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c.r, c.g, c.b);
  return buffer;
}

std::string points(const std::vector<Vec2>& pts) {
  std::ostringstream out;
  out.precision(6);
  for (const Vec2& p : pts) out << p.x() << "," << p.y() << " ";
  return out.str();
}

cv::Scalar bgrOf(Rgb c) { return {double(c.b), double(c.g), double(c.r)}; }
cv::Point pixel(const Vec2& p) { return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))}; }
int thickness(double width) { return std::max(1, static_cast<int>(std::lround(width))); }

std::vector<cv::Point> pixels(const std::vector<Vec2>& pts) {
  std::vector<cv::Point> out;
  for (const Vec2& p : pts) out.push_back(pixel(p));
  return out;
}

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontPixels = 22.0;  // cap height of the Hershey font at scale 1 is ~22 px

}  // namespace

SvgCanvas::SvgCanvas(int width, int height, const std::string& title) : width_(width), height_(height), title_(title) {
  body_.precision(6);
  rect({0, 0}, {double(width), double(height)}, {255, 255, 255});
}

void SvgCanvas::line(const Vec2& a, const Vec2& b, Rgb colour, double width, bool dashed) {
  body_ << "<line x1=\"" << a.x() << "\" y1=\"" << a.y() << "\" x2=\"" << b.x() << "\" y2=\"" << b.y() << "\" stroke=\""
        << css(colour) << "\" stroke-width=\"" << width << "\"" << (dashed ? " stroke-dasharray=\"6,4\"" : "")
        << "/>\n";
}

void SvgCanvas::polyline(const std::vector<Vec2>& pts, Rgb colour, double width) {
  body_ << "<polyline fill=\"none\" stroke=\"" << css(colour) << "\" stroke-width=\"" << width
        << "\" stroke-linejoin=\"round\" points=\"" << points(pts) << "\"/>\n";
}

void SvgCanvas::polygon(const std::vector<Vec2>& pts, Rgb fill, Rgb stroke) {
  body_ << "<polygon fill=\"" << css(fill) << "\" stroke=\"" << css(stroke) << "\" points=\"" << points(pts)
        << "\"/>\n";
}

void SvgCanvas::circle(const Vec2& c, double radius, Rgb fill, Rgb stroke) {
  body_ << "<circle cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" r=\"" << radius << "\" fill=\"" << css(fill)
        << "\" stroke=\"" << css(stroke) << "\"/>\n";
}

void SvgCanvas::rect(const Vec2& corner, const Vec2& size, Rgb fill) {
  body_ << "<rect x=\"" << corner.x() << "\" y=\"" << corner.y() << "\" width=\"" << size.x() << "\" height=\""
        << size.y() << "\" fill=\"" << css(fill) << "\"/>\n";
}

void SvgCanvas::text(const Vec2& at, const std::string& text, double size_px, Rgb colour, Anchor anchor) {
  const char* anchors[] = {"start", "middle", "end"};
  body_ << "<text x=\"" << at.x() << "\" y=\"" << at.y() << "\" font-family=\"sans-serif\" font-size=\"" << size_px
        << "\" fill=\"" << css(colour) << "\" text-anchor=\"" << anchors[static_cast<int>(anchor)] << "\">"
        << escapeXml(text) << "</text>\n";
}

void SvgCanvas::image(const cv::Mat& bgr, const Vec2& corner) {
  body_ << "<image x=\"" << corner.x() << "\" y=\"" << corner.y() << "\" width=\"" << bgr.cols << "\" height=\""
        << bgr.rows << "\" href=\"data:image/png;base64," << base64(encodePng(bgr)) << "\"/>\n";
}

std::string SvgCanvas::document() const {
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_ << "\" height=\"" << height_
      << "\" viewBox=\"0 0 " << width_ << " " << height_ << "\">\n<title>" << escapeXml(title_) << "</title>\n"
      << body_.str() << "</svg>\n";
  return out.str();
}

RasterCanvas::RasterCanvas(int width, int height) : image_(height, width, CV_8UC3, cv::Scalar(255, 255, 255)) {}

void RasterCanvas::line(const Vec2& a, const Vec2& b, Rgb colour, double width, bool dashed) {
  if (!dashed) {
    cv::line(image_, pixel(a), pixel(b), bgrOf(colour), thickness(width), cv::LINE_AA);
    return;
  }
  const double length = (b - a).norm();
  for (double s = 0; s < length; s += 10.0)
    cv::line(image_, pixel(a + (b - a) * (s / length)), pixel(a + (b - a) * (std::min(s + 6.0, length) / length)),
             bgrOf(colour), thickness(width), cv::LINE_AA);
}

void RasterCanvas::polyline(const std::vector<Vec2>& pts, Rgb colour, double width) {
  cv::polylines(image_, pixels(pts), false, bgrOf(colour), thickness(width), cv::LINE_AA);
}

void RasterCanvas::polygon(const std::vector<Vec2>& pts, Rgb fill, Rgb stroke) {
  const std::vector<std::vector<cv::Point>> shapes{pixels(pts)};
  cv::fillPoly(image_, shapes, bgrOf(fill), cv::LINE_AA);
  cv::polylines(image_, shapes, true, bgrOf(stroke), 1, cv::LINE_AA);
}

void RasterCanvas::circle(const Vec2& c, double radius, Rgb fill, Rgb stroke) {
  const int r = std::max(1, static_cast<int>(std::lround(radius)));
  cv::circle(image_, pixel(c), r, bgrOf(fill), cv::FILLED, cv::LINE_AA);
  cv::circle(image_, pixel(c), r, bgrOf(stroke), 1, cv::LINE_AA);
}

void RasterCanvas::rect(const Vec2& corner, const Vec2& size, Rgb fill) {
  cv::rectangle(image_, cv::Rect(pixel(corner), pixel(corner + size)), bgrOf(fill), cv::FILLED);
}

// The Hershey fonts are ASCII: a micro sign (UTF-8 C2 B5) is drawn as a "u"
// with a descender on its left, the rest as it is.
void RasterCanvas::text(const Vec2& at, const std::string& text, double size_px, Rgb colour, Anchor anchor) {
  static const std::string kMicro = "\xC2\xB5";
  const double scale = size_px / kFontPixels * 0.75;
  std::string ascii = text;
  std::vector<std::size_t> micro_at;  // indices of the "u"s standing for a micro sign
  for (std::size_t i = ascii.find(kMicro); i != std::string::npos; i = ascii.find(kMicro, i + 1)) {
    ascii.replace(i, kMicro.size(), "u");
    micro_at.push_back(i);
  }
  int baseline = 0;
  const cv::Size size = cv::getTextSize(ascii, kFont, scale, 1, &baseline);
  const double shift = anchor == Anchor::start ? 0.0 : anchor == Anchor::middle ? size.width / 2.0 : size.width;
  const Vec2 origin = at - Vec2(shift, 0);
  cv::putText(image_, ascii, pixel(origin), kFont, scale, bgrOf(colour), 1, cv::LINE_AA);
  for (std::size_t i : micro_at) {
    const double x = origin.x() + cv::getTextSize(ascii.substr(0, i), kFont, scale, 1, &baseline).width + 1.5 * scale;
    cv::line(image_, pixel({x + 1.5, origin.y() - 0.45 * size_px}), pixel({x + 1.5, origin.y() + 0.3 * size_px}),
             bgrOf(colour), 1, cv::LINE_AA);
  }
}

void RasterCanvas::image(const cv::Mat& bgr, const Vec2& corner) {
  const cv::Rect target(pixel(corner), bgr.size());
  const cv::Rect inside = target & cv::Rect(0, 0, image_.cols, image_.rows);
  if (inside.empty()) return;
  bgr(cv::Rect(inside.tl() - target.tl(), inside.size())).copyTo(image_(inside));
}

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0,
                        b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t triple = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(triple >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[triple & 63] : '=';
  }
  return out;
}

std::vector<std::uint8_t> encodePng(const cv::Mat& bgr) {
  std::vector<std::uint8_t> bytes;
  if (bgr.empty() || !cv::imencode(".png", bgr, bytes)) throw ExportError("cannot encode a PNG picture");
  return bytes;
}

std::string escapeXml(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw ExportError(path.string() + ": cannot write");
}

void writePng(const std::filesystem::path& path, const cv::Mat& bgr) {
  const std::vector<std::uint8_t> bytes = encodePng(bgr);
  writeText(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace tslam::app::exports
