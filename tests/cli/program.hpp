// Runs the vkface program built with the tests, as a user would from a shell, and captures what it says.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace vkface::testing {

struct ProgramRun {
    int status = -1;    // the exit status; -1 if it did not exit normally (a crash, an abort)
    std::string output; // standard output and standard error together
};

// `args` are passed as they are (no shell), in `workDir` (default: the current folder).
ProgramRun runVkface(const std::vector<std::string>& args, const std::filesystem::path& workDir = {});

// The bytes of a file ("" if it cannot be read).
std::string fileBytes(const std::filesystem::path& path);

} // namespace vkface::testing
