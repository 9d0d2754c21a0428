#pragma once
// The profiles' YAML texts, built into the binary from app/config/profiles/
// (the generated profile_texts.cpp).
#include <string_view>
#include <utility>
#include <vector>

namespace tslam::app::detail {

// (name, YAML text) of every profile, in name order.
const std::vector<std::pair<std::string_view, std::string_view>>& profileTexts();

}  // namespace tslam::app::detail
