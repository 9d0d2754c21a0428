#include <cmath>
#include <cstdio>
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

std::string controlCharacterIn(const std::string& path) {
  for (std::size_t i = 0; i < path.size(); ++i) {
    const auto c = static_cast<unsigned char>(path[i]);
    if (c < 0x20 || c == 0x7f) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      return std::string("contains the control character ") + code + " at position " + std::to_string(i) +
             " (an unterminated quote or a stray newline?)";
    }
  }
  return {};
}

const CLI::Validator kOutputPath = CLI::Validator(
    [](std::string& text) {
      if (text.empty()) return std::string("is empty");
      return controlCharacterIn(text);
    },
    "PATH");

const CLI::Validator kPositive = numberCheck("POSITIVE", "> 0", [](double v) { return v > 0.0; });
const CLI::Validator kNonNegative = numberCheck("NONNEGATIVE", ">= 0", [](double v) { return v >= 0.0; });

}  // namespace tslam::app::cli
