#include "engine/profile_report.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vkface {

std::vector<KernelRow> kernelRows(const std::vector<KernelStats>& stats, const Roofline& roofline) {
    std::vector<KernelRow> rows;
    for (const KernelStats& s : stats) {
        KernelRow r;
        r.stats = s;
        if (s.medianNs > 0) {
            r.gflops = double(s.info.flops) / s.medianNs;
            r.gbps = double(s.info.bytes) / s.medianNs;
            // The kernel's place under the roofline at its arithmetic intensity: below the ridge it is judged by
            // bandwidth, above it by the multiply-add peak. Arithmetic is fp32 in every kernel.
            const double attainable = roofline.attainableGflops(s.info.flops, s.info.bytes);
            if (s.info.flops == 0 || attainable < roofline.fp32Gflops) {
                r.roofline = roofline.readGBps > 0 ? r.gbps / roofline.readGBps : 0;
                r.bound = "memory";
            } else {
                r.roofline = r.gflops / attainable;
                r.bound = "compute";
            }
            if (roofline.dispatchUs > 0 && s.medianNs < 2e3 * roofline.dispatchUs) {
                r.bound = "launch";
            }
        }
        rows.push_back(std::move(r));
    }
    return rows;
}

std::string kernelTable(const std::vector<KernelRow>& rows) {
    std::size_t nameWidth = 6, kernelWidth = 6, shapeWidth = 6;
    for (const KernelRow& r : rows) {
        nameWidth = std::max(nameWidth, r.stats.info.label.size());
        kernelWidth = std::max(kernelWidth, r.stats.info.kernel.size());
        shapeWidth = std::max(shapeWidth, r.stats.info.shapes.size());
    }
    std::string out = fmt::format("{:<{}}  {:<{}}  {:<{}}  {:>10}  {:>10}  {:>10}  {:>9}  {:>8}  {:>8}  {}\n", "kernel",
                                  nameWidth, "op", kernelWidth, "shapes", shapeWidth, "median us", "min us", "max us",
                                  "GFLOP/s", "GB/s", "roofline", "bound");
    double total = 0;
    for (const KernelRow& r : rows) {
        const KernelStats& s = r.stats;
        total += s.medianNs;
        if (s.info.kernel == kBarrier) {
            out += fmt::format("{:<{}}  {:<{}}  {:<{}}  {:>10.1f}  {:>10.1f}  {:>10.1f}  {:>9}  {:>8}  {:>8}\n",
                               s.info.label, nameWidth, "", kernelWidth, "", shapeWidth, s.medianNs / 1e3,
                               s.minNs / 1e3, s.maxNs / 1e3, "-", "-", "-");
            continue;
        }
        out +=
            fmt::format("{:<{}}  {:<{}}  {:<{}}  {:>10.1f}  {:>10.1f}  {:>10.1f}  {:>9.2f}  {:>8.2f}  {:>7.0f}%  {}\n",
                        s.info.label, nameWidth, s.info.kernel, kernelWidth, s.info.shapes, shapeWidth,
                        s.medianNs / 1e3, s.minNs / 1e3, s.maxNs / 1e3, r.gflops, r.gbps, 100 * r.roofline, r.bound);
    }
    out += fmt::format("{:<{}}  {:>{}.1f} us (sum of the medians: kernels and barriers)\n", "total", nameWidth,
                       total / 1e3, kernelWidth + shapeWidth + 14);
    return out;
}

std::string chromeTrace(const std::vector<KernelRow>& rows, const std::vector<TraceRun>& runs,
                        const std::string& device) {
    nlohmann::json events = nlohmann::json::array();
    events.push_back({{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"args", {{"name", "vkface: " + device}}}});
    events.push_back({{"name", "thread_name"}, {"ph", "M"}, {"pid", 1}, {"tid", 1}, {"args", {{"name", "queue"}}}});
    double base = 0;
    for (std::size_t run = 0; run < runs.size(); ++run) {
        const auto& spans = runs[run].spans;
        double end = base;
        for (std::size_t i = 0; i < spans.size() && i < rows.size(); ++i) {
            const KernelRow& r = rows[i];
            const double start = base + spans[i].first, duration = spans[i].second - spans[i].first;
            events.push_back({{"name", r.stats.info.label},
                              {"cat", r.stats.info.kernel},
                              {"ph", "X"},
                              {"pid", 1},
                              {"tid", 1},
                              {"ts", start / 1e3},
                              {"dur", duration / 1e3},
                              {"args",
                               {{"shapes", r.stats.info.shapes},
                                {"run", run},
                                {"flops", r.stats.info.flops},
                                {"bytes", r.stats.info.bytes},
                                {"median_us", r.stats.medianNs / 1e3},
                                {"gflops_at_median", r.gflops},
                                {"gbps_at_median", r.gbps},
                                {"roofline_fraction", r.roofline},
                                {"bound", r.bound}}}});
            end = std::max(end, start + duration);
        }
        base = end + 1000.0; // 1 us gap between runs
    }
    nlohmann::json trace = {{"traceEvents", events}, {"displayTimeUnit", "ms"}, {"otherData", {{"device", device}}}};
    return trace.dump(1);
}

} // namespace vkface
