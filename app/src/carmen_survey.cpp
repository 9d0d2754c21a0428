#include "tslam/app/carmen_survey.hpp"

#include "tslam/hal/carmen/carmen_source.hpp"

namespace tslam::app {

SurveySummary runCarmenSurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options) {
  hal::carmen::CarmenSource source(log);
  SurveyInput input;
  input.name = log.string();
  input.source = &source;
  return runSurvey(config, input, options);
}

}  // namespace tslam::app
