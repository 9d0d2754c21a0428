#pragma once
// A survey on a CARMEN laser log (`tunnelslam run --carmen LOG`): the log's
// wheel odometry and front laser through the same pipeline as any run.
#include <filesystem>

#include "tslam/app/config.hpp"
#include "tslam/app/survey.hpp"

namespace tslam::app {

// Throws hal::carmen::CarmenLogError when the log cannot be read at all.
SurveySummary runCarmenSurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options);

}  // namespace tslam::app
