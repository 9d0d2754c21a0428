#include "report_html.hpp"

#include <algorithm>
#include <iomanip>
#include <map>
#include <numeric>
#include <sstream>

#include "canvas.hpp"

namespace tslam::app::exports {

namespace {

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 2em auto; max-width: 1250px; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.92em; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.disagrees td.status { background: #f4a6a6; font-weight: bold; }
tr.suspect td.status { background: #fbe3a0; font-weight: bold; }
tr.agrees td.status { background: #c8e9c8; }
tr.not_surveyed td { color: #888; }
figure { margin: 1em 0; } figure svg { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; margin-top: 0.3em; }
.note { font-size: 0.9em; color: #444; }
p.answer { font-size: 1.25em; font-weight: bold; padding: 0.5em 0.8em; border-left: 6px solid #d7191c; background: #fdf0f0; }
p.answer.none { border-left-color: #1a9641; background: #eef8ee; }
.zoomable svg { cursor: grab; }
.hint { font-size: 0.85em; color: #666; }
)";

// Pan (drag) and zoom (wheel) on every figure's SVG by moving its viewBox;
// double-click restores it. Inline: the report fetches nothing.
constexpr const char* kZoomScript = R"(
document.querySelectorAll('.zoomable svg').forEach(function (svg) {
  var vb = svg.viewBox.baseVal, home = [vb.x, vb.y, vb.width, vb.height], drag = null;
  function local(e) {
    var r = svg.getBoundingClientRect();
    return [vb.x + (e.clientX - r.left) / r.width * vb.width, vb.y + (e.clientY - r.top) / r.height * vb.height];
  }
  svg.addEventListener('wheel', function (e) {
    e.preventDefault();
    var f = e.deltaY < 0 ? 0.8 : 1.25, m = local(e);
    vb.x = m[0] - (m[0] - vb.x) * f; vb.y = m[1] - (m[1] - vb.y) * f; vb.width *= f; vb.height *= f;
  }, {passive: false});
  svg.addEventListener('mousedown', function (e) { drag = [e.clientX, e.clientY]; e.preventDefault(); });
  window.addEventListener('mouseup', function () { drag = null; });
  svg.addEventListener('mousemove', function (e) {
    if (!drag) return;
    var r = svg.getBoundingClientRect();
    vb.x -= (e.clientX - drag[0]) / r.width * vb.width; vb.y -= (e.clientY - drag[1]) / r.height * vb.height;
    drag = [e.clientX, e.clientY];
  });
  svg.addEventListener('dblclick', function () { vb.x = home[0]; vb.y = home[1]; vb.width = home[2]; vb.height = home[3]; });
});
)";

constexpr const char* kMicroSvPerHour = "\xC2\xB5Sv/h";

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

void table(std::ostringstream& out, const std::vector<std::string>& header,
           const std::vector<std::vector<std::string>>& rows) {
  out << "<table><tr>";
  for (const auto& h : header) out << "<th>" << escapeXml(h) << "</th>";
  out << "</tr>\n";
  for (const auto& row : rows) {
    out << "<tr>";
    for (const auto& cell : row) out << "<td>" << escapeXml(cell) << "</td>";
    out << "</tr>\n";
  }
  out << "</table>\n";
}

std::string scoreLine(const DetectionScore& s) {
  std::ostringstream out;
  out << s.faulty_flagged << " of " << s.faulty_surveyed << " faulty monitors flagged; " << s.healthy_flagged << " of "
      << s.healthy_surveyed << " healthy monitors flagged";
  if (s.faulty_not_surveyed + s.healthy_not_surveyed > 0)
    out << " (not passed by the robot: " << s.faulty_not_surveyed << " faulty, " << s.healthy_not_surveyed
        << " healthy)";
  return out.str();
}

// "2 monitors suspected faulty: mon-003 (reads 0 uSv/h, the robot expects 4.1 +- 0.6), ..."
std::string answerOf(const std::vector<MonitorVerdict>& verdicts) {
  std::vector<const MonitorVerdict*> flagged;
  int not_surveyed = 0;
  for (const auto& v : verdicts) {
    if (v.flagged()) flagged.push_back(&v);
    if (v.status == MonitorStatus::not_surveyed) ++not_surveyed;
  }
  std::stable_sort(flagged.begin(), flagged.end(),
                   [](const MonitorVerdict* a, const MonitorVerdict* b) { return std::abs(a->z) > std::abs(b->z); });
  std::ostringstream out;
  if (flagged.empty())
    out << "No monitor suspected faulty (" << verdicts.size() - static_cast<std::size_t>(not_surveyed) << " judged)";
  else
    out << flagged.size() << (flagged.size() == 1 ? " monitor" : " monitors") << " suspected faulty: ";
  for (std::size_t i = 0; i < flagged.size(); ++i) {
    const MonitorVerdict& v = *flagged[i];
    out << (i ? "; " : "") << v.monitor.id << " (reads " << fixed(v.monitor.reading_uSv_h, 3) << " " << kMicroSvPerHour
        << ", the robot expects " << fixed(v.expected_uSv_h, 3) << " \xC2\xB1 " << fixed(v.sigma_uSv_h, 3) << ", z "
        << fixed(v.z, 1) << ")";
  }
  if (not_surveyed > 0) out << ". " << not_surveyed << " not surveyed (the robot did not pass them)";
  out << ".";
  return out.str();
}

void verdictTable(std::ostringstream& out, const ReportContent& c) {
  std::vector<std::size_t> order(c.verdicts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto& va = c.verdicts[a];
    const auto& vb = c.verdicts[b];
    if (severityRank(va.status) != severityRank(vb.status)) return severityRank(va.status) < severityRank(vb.status);
    return std::abs(va.z) > std::abs(vb.z);
  });
  const std::map<std::string, std::string> truth(c.truth.begin(), c.truth.end());
  const std::string unit = std::string(" [") + kMicroSvPerHour + "]";
  out << "<table id=\"verdicts\"><tr><th>monitor</th><th>status</th><th>chainage [m]</th><th>reading" << unit
      << "</th><th>robot expected" << unit << "</th><th>sigma" << unit << "</th><th>of which placement" << unit
      << "</th><th>z</th><th>threshold |z|</th><th>margin [sigma]</th><th>robot readings</th><th>robot counts</th>"
         "<th>counting [s]</th><th>status with EKF only</th>"
      << (truth.empty() ? "" : "<th>simulator truth</th>") << "</tr>\n";
  for (std::size_t i : order) {
    const MonitorVerdict& v = c.verdicts[i];
    const bool judged = v.status != MonitorStatus::not_surveyed;
    auto num = [judged](double x, int digits) { return judged ? fixed(x, digits) : std::string("-"); };
    out << "<tr class=\"" << toString(v.status) << "\"><td>" << escapeXml(v.monitor.id) << "</td><td class=\"status\">"
        << toString(v.status) << "</td><td class=\"num\">" << fixed(v.chainage_m, 1) << "</td><td class=\"num\">"
        << fixed(v.monitor.reading_uSv_h, 3) << "</td><td class=\"num\">" << num(v.expected_uSv_h, 3)
        << "</td><td class=\"num\">" << num(v.sigma_uSv_h, 3) << "</td><td class=\"num\">"
        << num(v.sigma_placement_uSv_h, 4) << "</td><td class=\"num\">" << num(v.z, 1) << "</td><td class=\"num\">"
        << fixed(v.z_threshold, 2) << "</td><td class=\"num\">" << num(v.margin, 1) << "</td><td class=\"num\">"
        << v.readings << "</td><td class=\"num\">" << v.counts << "</td><td class=\"num\">" << fixed(v.counting_s, 0)
        << "</td><td>" << (i < c.verdicts_ekf.size() ? toString(c.verdicts_ekf[i].status) : "") << "</td>";
    if (!truth.empty()) {
      const auto t = truth.find(v.monitor.id);
      out << "<td>" << escapeXml(t == truth.end() ? "?" : t->second) << "</td>";
    }
    out << "</tr>\n";
  }
  out << "</table>\n";
}

}  // namespace

std::string renderReportHtml(const ReportContent& c) {
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << escapeXml(c.title)
      << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n<h1>" << escapeXml(c.title) << "</h1>\n";
  if (!c.verdicts.empty()) {
    const std::string answer = answerOf(c.verdicts);
    out << "<p id=\"answer\" class=\"answer" << (answer.rfind("No monitor", 0) == 0 ? " none" : "") << "\">"
        << escapeXml(answer) << "</p>\n";
  }
  out << "<h2>Survey</h2>\n<table id=\"summary\">\n";
  for (const auto& [label, value] : c.summary)
    out << "<tr><th>" << escapeXml(label) << "</th><td>" << escapeXml(value) << "</td></tr>\n";
  out << "</table>\n";
  if (!c.accuracy.empty()) {
    out << "<h2>Accuracy against ground truth</h2>\n";
    table(out, c.accuracy_header, c.accuracy);
  }
  out << "<h2>Fixed monitors</h2>\n";
  if (c.score) out << "<p id=\"score\">Optimised placement: " << escapeXml(scoreLine(*c.score)) << ".</p>\n";
  if (c.score_ekf) out << "<p>EKF-only placement: " << escapeXml(scoreLine(*c.score_ekf)) << ".</p>\n";
  if (c.verdicts.empty())
    out << "<p>No monitor table was given.</p>\n";
  else
    verdictTable(out, c);
  if (!c.figures.empty()) out << "<p class=\"hint\">Figures: wheel to zoom, drag to pan, double-click to reset.</p>\n";
  for (const ReportFigure& f : c.figures)
    out << "<h2>" << escapeXml(f.title) << "</h2>\n<figure id=\"" << f.id << "\" class=\"zoomable\">\n"
        << f.svg << "<figcaption>" << escapeXml(f.caption) << "</figcaption>\n</figure>\n";
  if (!c.notes.empty()) {
    out << "<h2>Notes</h2>\n<ul class=\"note\">\n";
    for (const auto& n : c.notes) out << "<li>" << escapeXml(n) << "</li>\n";
    out << "</ul>\n";
  }
  out << "<script>" << kZoomScript << "</script>\n</body>\n</html>\n";
  return out.str();
}

}  // namespace tslam::app::exports
