#include <cmath>
#include <string>

#include "commands.hpp"

namespace tslam::app::cli {

namespace {

// The whole text a finite number that `accept` takes; the message says what was wanted.
CLI::Validator numberCheck(const std::string& name, const std::string& wanted, bool (*accept)(double)) {
  return CLI::Validator(
      [wanted, accept](std::string& text) -> std::string {
        const std::string not_finite = "'" + text + "' is not a finite number";
        std::size_t used = 0;
        double value = 0.0;
        try {
          value = std::stod(text, &used);  // throws on an empty or non-numeric text
        } catch (const std::exception&) {
          return not_finite;
        }
        if (used != text.size() || !std::isfinite(value)) return not_finite;
        if (!accept(value)) return "must be " + wanted + ", got " + text;
        return {};
      },
      name);
}

}  // namespace

const CLI::Validator kPositive = numberCheck("POSITIVE", "> 0", [](double v) { return v > 0.0; });
const CLI::Validator kNonNegative = numberCheck("NONNEGATIVE", ">= 0", [](double v) { return v >= 0.0; });

}  // namespace tslam::app::cli
