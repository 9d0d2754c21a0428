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
)";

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
  out << "<table id=\"verdicts\"><tr><th>monitor</th><th>status</th><th>chainage [m]</th><th>reading [uSv/h]</th>"
         "<th>robot expected [uSv/h]</th><th>sigma [uSv/h]</th><th>z</th><th>robot counts</th><th>counting [s]</th>"
         "<th>status with EKF only</th>"
      << (truth.empty() ? "" : "<th>simulator truth</th>") << "</tr>\n";
  for (std::size_t i : order) {
    const MonitorVerdict& v = c.verdicts[i];
    const bool judged = v.status != MonitorStatus::not_surveyed;
    auto num = [judged](double x, int digits) { return judged ? fixed(x, digits) : std::string("-"); };
    out << "<tr class=\"" << toString(v.status) << "\"><td>" << escapeXml(v.monitor.id) << "</td><td class=\"status\">"
        << toString(v.status) << "</td><td class=\"num\">" << fixed(v.chainage_m, 1) << "</td><td class=\"num\">"
        << fixed(v.monitor.reading_uSv_h, 3) << "</td><td class=\"num\">" << num(v.expected_uSv_h, 3)
        << "</td><td class=\"num\">" << num(v.sigma_uSv_h, 3) << "</td><td class=\"num\">" << num(v.z, 1)
        << "</td><td class=\"num\">" << v.counts << "</td><td class=\"num\">" << fixed(v.counting_s, 0) << "</td><td>"
        << (i < c.verdicts_ekf.size() ? toString(c.verdicts_ekf[i].status) : "") << "</td>";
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
  for (const ReportFigure& f : c.figures)
    out << "<h2>" << escapeXml(f.title) << "</h2>\n<figure id=\"" << f.id << "\">\n"
        << f.svg << "<figcaption>" << escapeXml(f.caption) << "</figcaption>\n</figure>\n";
  if (!c.notes.empty()) {
    out << "<h2>Notes</h2>\n<ul class=\"note\">\n";
    for (const auto& n : c.notes) out << "<li>" << escapeXml(n) << "</li>\n";
    out << "</ul>\n";
  }
  out << "</body>\n</html>\n";
  return out.str();
}

}  // namespace tslam::app::exports
