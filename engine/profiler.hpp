// Per-kernel timing with timestamp queries. Attached to a Recorder (as its DispatchObserver), the profiler
// brackets every dispatch with timestamps and remembers what the dispatch was (its node name, shapes and
// the op's count of arithmetic and bytes). Neighbouring dispatches share the timestamp between them: a
// kernel's time runs from the end of the previous command to its own end. Pipeline barriers between two
// dispatches get an entry of their own, named kBarrier, timed to the start of the next dispatch, so that what
// a barrier costs (on lavapipe, with timestamps pending, a wake-up of its rasterizer threads: mostly the
// profiler's own cost) is not counted in the kernel after it. A recording without a profiler attached contains
// no queries.
//
// Each recorded command buffer uses one slot of the profiler: begin(cmd, slot) resets that slot's queries
// inside the command buffer, so it can be replayed any number of times. collect(slot) reads the slot's
// results once its submission has finished, without waiting, so a pipeline reads frame t-1's timings
// while frame t runs.
#pragma once

#include "engine/recorder.hpp"

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vkface {

// The label and kernel of the entries that time a pipeline barrier (between the dispatches around it).
inline constexpr std::string_view kBarrier = "barrier";

struct KernelSamples {
    DispatchInfo info;
    std::vector<double> nanoseconds; // one per collected run
};

struct KernelStats {
    DispatchInfo info;
    double medianNs = 0, minNs = 0, maxNs = 0;
    std::size_t samples = 0;
};

class Profiler : public DispatchObserver {
public:
    // Room for maxDispatches dispatches and as many barriers in each slot's recording.
    static Result<std::unique_ptr<Profiler>> create(DeviceContext& device, std::uint32_t maxDispatches,
                                                    std::uint32_t slots = 2);
    ~Profiler() override;

    // Starts profiling the command buffer being recorded into slot `slot`; must come before its dispatches.
    void begin(VkCommandBuffer cmd, std::uint32_t slot);
    void beforeDispatch(VkCommandBuffer cmd, const DispatchInfo& info) override;
    void afterDispatch(VkCommandBuffer cmd, const DispatchInfo& info) override;
    void afterBarrier(VkCommandBuffer cmd) override;

    // Adds the timings of slot's last finished run; false when they are not available yet.
    Result<bool> collect(std::uint32_t slot);
    // The dispatches (and barriers) recorded in slot `slot`, in order, with every collected sample.
    const std::vector<KernelSamples>& samples(std::uint32_t slot) const { return slots_[slot].kernels; }
    std::vector<KernelStats> stats(std::uint32_t slot) const;
    // Start and end of each entry of the last collected run, in ns from the first one (for traces).
    const std::vector<std::pair<double, double>>& lastRun(std::uint32_t slot) const { return slots_[slot].lastRun; }
    void clearSamples();

private:
    struct Slot {
        UniqueQueryPool pool;
        std::vector<KernelSamples> kernels;
        std::vector<std::pair<double, double>> lastRun;
        std::uint32_t used = 0;       // entries timed: dispatches and barriers
        std::uint32_t dispatches = 0; // of them, dispatches
        bool barrierPending = false;  // a barrier followed the last dispatch: timed before the next
    };
    Profiler() = default;

    DeviceContext* device_ = nullptr;
    std::uint32_t maxDispatches_ = 0;
    std::uint64_t validMask_ = ~0ull;
    double periodNs_ = 1.0;
    std::vector<Slot> slots_;
    Slot* recording_ = nullptr;
    VkPipelineStageFlagBits endStage_ = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT; // of the timestamp after a dispatch
};

double median(std::vector<double> values);

// Records `record` into a fresh command buffer with a profiler attached and runs it runs + 1 times, recording
// it anew each time (for work that is built per run, such as a microkernel or a layer being tuned); the first
// run warms up and is checked by `check`, the others are timed. Returns each timed run's total over its
// entries (dispatches and the barriers between them), in nanoseconds. `what` names the work in errors.
Result<std::vector<double>> profileRecordings(DeviceContext& device, std::uint32_t runs,
                                              const std::function<void(Recorder&)>& record,
                                              const std::function<Result<void>()>& check, std::string_view what);

} // namespace vkface
