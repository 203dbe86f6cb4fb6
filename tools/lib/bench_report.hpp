// The parts of `vkface bench` that are shared by its single-network and whole-frame modes: timing of a
// recorded command buffer with and without the profiler, and printing the result.
#pragma once

#include "engine/profile_report.hpp"
#include "engine/recorded_commands.hpp"
#include "tools/lib/timing.hpp"

#include <string>

namespace vkface::tools {

struct ProfiledTiming {
    Timing plain;    // the command buffer without timestamps
    Timing profiled; // the same work recorded with the profiler attached
    std::vector<KernelRow> rows;
    std::vector<TraceRun> trace; // up to a few runs, for the trace file
};

// Records `body` twice (without and with a profiler), times `runs` submissions of each after `warmup`, and
// gathers per-kernel statistics. `body` must record the same work every time it is called.
Result<ProfiledTiming> profileCommands(DeviceContext& device, const std::string& name, std::size_t warmup,
                                       std::size_t runs, const Roofline& roofline,
                                       const std::function<Result<void>(Recorder&)>& body);

// Writes the trace to `path` (a clear error if it cannot be written).
Result<void> writeTrace(const std::string& path, const ProfiledTiming& t, const std::string& device);

std::string formatBytes(std::uint64_t bytes); // "86.0 MiB"

} // namespace vkface::tools
