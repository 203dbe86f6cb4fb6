// The table of one profiled training step (vkface train-bench --profile, vkface train --profile): the time of
// each op's dispatches of each kernel, summed from the profiler's timestamps, largest first, with GFLOP/s.
#pragma once

#include "engine/profiler.hpp"

#include <string>

namespace vkface::tools {

std::string stepProfileTable(const Profiler& profiler, std::uint32_t slot = 0);

} // namespace vkface::tools
