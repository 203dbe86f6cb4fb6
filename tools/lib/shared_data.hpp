// Where the commands' defaults find the project's shared data (../shared beside the repository: the Harvard
// sentences, the assets): relative to the repository this vkface was built from, so a default works from
// any current folder. Paths a user gives are taken as given (relative to the current folder).
#pragma once

#include <filesystem>
#include <string_view>

namespace vkface::tools {

// `relative` under the shared folder, e.g. sharedData("data/harvard-sentences.txt").
std::filesystem::path sharedData(std::string_view relative);

} // namespace vkface::tools
