// Reports of a profile (profiler.hpp): a text table per kernel, and Chrome trace-event JSON, which opens in
// Perfetto (ui.perfetto.dev) and chrome://tracing. Kernel names are the network's node names.
#pragma once

#include "engine/profiler.hpp"
#include "engine/roofline.hpp"

#include <string>
#include <vector>

namespace vkface {

struct KernelRow {
    KernelStats stats;
    double gflops = 0; // at the median time
    double gbps = 0;
    double roofline = 0; // fraction of the attainable rate (roofline.hpp) at the kernel's intensity
    // What bounds the kernel: "memory" or "compute" (the roofline that `roofline` is a fraction of: below or above
    // its ridge), or "launch" where the median is under twice the device's dispatch floor, so that at least half
    // the time is the fixed cost of a dispatch, whatever the kernel does.
    std::string bound;
};

std::vector<KernelRow> kernelRows(const std::vector<KernelStats>& stats, const Roofline& roofline);
// One line per kernel: name, kernel, shapes, median/min/max in microseconds, GFLOP/s, GB/s, % of roofline,
// what bounds it; and a total line.
std::string kernelTable(const std::vector<KernelRow>& rows);

struct TraceRun {
    std::vector<std::pair<double, double>> spans; // start and end of each kernel, ns, in rows' order
};
// A trace with the given runs laid end to end on one track, plus the table's figures in each event's args.
std::string chromeTrace(const std::vector<KernelRow>& rows, const std::vector<TraceRun>& runs,
                        const std::string& device);

} // namespace vkface
