#include <string>

#include "profile_texts.hpp"
#include "tslam/app/config.hpp"

namespace tslam::app {

std::vector<std::string> profileNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::profileTexts()) names.emplace_back(name);
  return names;
}

Config withProfile(const std::string& name, Config base) {
  for (const auto& [profile, text] : detail::profileTexts())
    if (profile == name) return parseConfig(std::string(text), "profile '" + name + "'", std::move(base));
  std::string known;
  for (const auto& n : profileNames()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError({"unknown profile '" + name + "' (profiles: " + known + ")"});
}

}  // namespace tslam::app
