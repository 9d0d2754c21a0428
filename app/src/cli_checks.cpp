#include <cmath>
#include <string>

#include "commands.hpp"

namespace tslam::app::cli {

namespace {

// The whole text a finite number that `accept` takes; the message says what was wanted.
CLI::Validator numberCheck(const std::string& name, const std::string& wanted, bool (*accept)(double)) {
  return CLI::Validator(
      [wanted, accept](std::string& text) -> std::string {
        std::size_t used = 0;
        double value = 0.0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0 || !std::isfinite(value)) return "'" + text + "' is not a finite number";
        if (!accept(value)) return "must be " + wanted + ", got " + text;
        return {};
      },
      name);
}

}  // namespace

const CLI::Validator kPositive = numberCheck("POSITIVE", "> 0", [](double v) { return v > 0.0; });
const CLI::Validator kNonNegative = numberCheck("NONNEGATIVE", ">= 0", [](double v) { return v >= 0.0; });

}  // namespace tslam::app::cli
