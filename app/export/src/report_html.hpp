#pragma once
// The one-file HTML report: nothing is fetched (styles inline, plots as
// inline SVG), so it opens offline on any machine.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tslam/app/export/export_run.hpp"

namespace tslam::app::exports {

struct ReportFigure {
  std::string id, title, svg, caption;
};

struct ReportContent {
  std::string title;
  std::vector<std::pair<std::string, std::string>> summary;  // label, value
  std::vector<std::vector<std::string>> accuracy;            // rows: stage, then values
  std::vector<std::string> accuracy_header;
  std::optional<DetectionScore> score, score_ekf;
  std::vector<ReportFigure> figures;
  std::vector<MonitorVerdict> verdicts;                    // any order; shown faulty first
  std::vector<MonitorVerdict> verdicts_ekf;                // same order as verdicts
  std::vector<std::pair<std::string, std::string>> truth;  // monitor id -> fault (sim only)
  std::vector<std::string> notes;
};

std::string renderReportHtml(const ReportContent& content);

}  // namespace tslam::app::exports
