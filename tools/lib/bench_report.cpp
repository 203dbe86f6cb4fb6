#include "tools/lib/bench_report.hpp"

#include "core/files.hpp"

#include <fmt/format.h>

namespace vkface::tools {

namespace {
constexpr std::size_t kTraceRuns = 3;
}

Result<ProfiledTiming> profileCommands(DeviceContext& device, const std::string& name, std::size_t warmup,
                                       std::size_t runs, const Roofline& roofline,
                                       const std::function<Result<void>(Recorder&)>& body) {
    ProfiledTiming out;
    VKFACE_ASSIGN(RecordedCommands plain, RecordedCommands::create(device, name));
    VKFACE_TRY(plain.record(0, body));
    if (!device.features().timestamps) {
        VKFACE_ASSIGN(out.plain, timeRuns(warmup, runs, [&] { return plain.submitAndWait(0); }));
        return out;
    }
    VKFACE_ASSIGN(std::unique_ptr<Profiler> profiler, Profiler::create(device, 4096, 1));
    VKFACE_ASSIGN(RecordedCommands profiled, RecordedCommands::create(device, name + " (profiled)"));
    VKFACE_TRY(profiled.record(0, body, profiler.get(), 0));
    std::size_t collected = 0, calls = 0;
    // Plain and profiled runs alternate, so that the overhead is not confused with the machine's drift.
    VKFACE_ASSIGN(auto timings, timeAlternating(
                                    warmup, runs, [&] { return plain.submitAndWait(0); },
                                    [&]() -> Result<void> {
                                        VKFACE_TRY(profiled.submitAndWait(0));
                                        if (calls++ < warmup) {
                                            return {}; // a warm-up run: its timestamps are not kept
                                        }
                                        VKFACE_ASSIGN(bool ready, profiler->collect(0));
                                        if (ready && out.trace.size() < kTraceRuns) {
                                            out.trace.push_back({profiler->lastRun(0)});
                                        }
                                        collected += ready ? 1 : 0;
                                        return {};
                                    }));
    out.plain = timings.first;
    out.profiled = timings.second;
    if (collected == 0) {
        return makeError("no timestamps came back from the profiled runs");
    }
    out.rows = kernelRows(profiler->stats(0), roofline);
    return out;
}

Result<void> writeTrace(const std::string& path, const ProfiledTiming& t, const std::string& device) {
    if (Result<void> written = replaceFile(path, chromeTrace(t.rows, t.trace, device)); !written) {
        return std::move(written).error().context(fmt::format("could not write the trace to {}", path));
    }
    return {};
}

std::string formatBytes(std::uint64_t bytes) {
    return fmt::format("{:.1f} MiB", bytes / 1048576.0);
}

} // namespace vkface::tools
