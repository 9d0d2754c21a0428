// libFuzzer: the text formats on arbitrary bytes, one target per format
// (TSLAM_FUZZ_TEXT_FORMAT: g2o, tum, relations, carmen, config, site). Each
// may only refuse with its own documented error type; anything else is a
// finding. Each target links only its reader's library, so only its header.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#if TSLAM_FUZZ_TEXT_FORMAT == 1
#include "tslam/graph/g2o_io.hpp"
#elif TSLAM_FUZZ_TEXT_FORMAT == 2 || TSLAM_FUZZ_TEXT_FORMAT == 3
#include "tslam/app/evaluation.hpp"
#elif TSLAM_FUZZ_TEXT_FORMAT == 4
#include "tslam/hal/carmen/carmen_log.hpp"
#elif TSLAM_FUZZ_TEXT_FORMAT == 5
#include "tslam/app/config.hpp"
#elif TSLAM_FUZZ_TEXT_FORMAT == 6
#include "tslam/app/config_schema.hpp"
#include "tslam/app/site.hpp"
#endif

namespace {

void parse(const std::string& text) {
#if TSLAM_FUZZ_TEXT_FORMAT == 1
  std::istringstream in(text);
  try {
    tslam::graph::readG2o(in, "fuzz.g2o");
  } catch (const tslam::graph::G2oError&) {
  }
#elif TSLAM_FUZZ_TEXT_FORMAT == 2
  try {
    tslam::app::eval::parseTumTrajectory(text, "fuzz.tum");
  } catch (const tslam::app::eval::EvaluationError&) {
  }
#elif TSLAM_FUZZ_TEXT_FORMAT == 3
  try {
    tslam::app::eval::parseRelations(text, "fuzz.relations");
  } catch (const tslam::app::eval::EvaluationError&) {
  }
#elif TSLAM_FUZZ_TEXT_FORMAT == 4
  try {
    auto log = tslam::hal::carmen::parseLogText(text, "fuzz.clf");  // bad lines are counted, never thrown
    tslam::hal::carmen::retimeInFileOrder(log, 5);
  } catch (const tslam::hal::carmen::CarmenLogError&) {
  }
#elif TSLAM_FUZZ_TEXT_FORMAT == 5
  try {
    tslam::app::parseConfig(text, "fuzz.yaml");
  } catch (const tslam::app::ConfigError&) {
  }
#elif TSLAM_FUZZ_TEXT_FORMAT == 6
  try {
    tslam::app::parseSite(text, "fuzz.site.yaml");
  } catch (const tslam::app::ConfigError&) {
  }
#else
#error "TSLAM_FUZZ_TEXT_FORMAT: 1 g2o, 2 tum, 3 relations, 4 carmen, 5 config, 6 site"
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  parse(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
