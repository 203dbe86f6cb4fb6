#include "engine/profiler.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface {

double median(std::vector<double> v) {
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Result<std::unique_ptr<Profiler>> Profiler::create(DeviceContext& device, std::uint32_t maxDispatches,
                                                   std::uint32_t slots) {
    if (!device.features().timestamps) {
        return makeError(fmt::format("device '{}' has no timestamps on its compute queue, so kernels cannot be "
                                     "timed; run without profiling",
                                     device.info().name),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    VKFACE_CHECK(maxDispatches > 0 && slots > 0);
    std::unique_ptr<Profiler> p(new Profiler());
    p->device_ = &device;
    p->maxDispatches_ = maxDispatches;
    p->periodNs_ = device.limits().timestampPeriodNs;
    // lavapipe runs each dispatch to its end before it reads the next command, and takes a timestamp at the top
    // of the pipe when it reads it, where at a later stage it first flushes its rasterizer, whose threads then
    // wake for an empty scene. Its pipeline barriers do that flush too, so that at the top of the pipe a run of
    // dispatches between two barriers costs one wake-up instead of one per timestamp (about half the cost of a
    // timestamp with a barrier every four dispatches). Elsewhere the top of the pipe would not wait for the
    // dispatch.
    if (device.driverId() == VK_DRIVER_ID_MESA_LLVMPIPE) {
        p->endStage_ = VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT;
    }
    std::uint32_t familyCount = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(device.physicalDevice(), &familyCount, nullptr);
    std::vector<VkQueueFamilyProperties> families(familyCount);
    vkGetPhysicalDeviceQueueFamilyProperties(device.physicalDevice(), &familyCount, families.data());
    const std::uint32_t bits = families[device.queueFamily()].timestampValidBits;
    p->validMask_ = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
    p->slots_.resize(slots);
    for (std::uint32_t i = 0; i < slots; ++i) {
        VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        info.queryType = VK_QUERY_TYPE_TIMESTAMP;
        info.queryCount = 2 * maxDispatches + 1;
        VkQueryPool pool = VK_NULL_HANDLE;
        VK_TRY(vkCreateQueryPool(device.device(), &info, nullptr, &pool), "creating a timestamp query pool");
        p->slots_[i].pool = UniqueQueryPool(device.device(), pool);
        device.setName(pool, VK_OBJECT_TYPE_QUERY_POOL, fmt::format("profiler slot {}", i));
    }
    return p;
}

Profiler::~Profiler() = default;

void Profiler::begin(VkCommandBuffer cmd, std::uint32_t slot) {
    VKFACE_CHECK(slot < slots_.size());
    recording_ = &slots_[slot];
    recording_->kernels.clear();
    recording_->lastRun.clear();
    recording_->used = 0;
    recording_->dispatches = 0;
    recording_->barrierPending = false;
    vkCmdResetQueryPool(cmd, recording_->pool.get(), 0, 2 * maxDispatches_ + 1);
}

void Profiler::beforeDispatch(VkCommandBuffer cmd, const DispatchInfo& info) {
    VKFACE_CHECK_MSG(recording_, "Profiler::begin was not called for this command buffer");
    VKFACE_CHECK_MSG(recording_->dispatches < maxDispatches_, "more dispatches than the profiler was made for");
    // A barrier since the last dispatch ends where this dispatch starts: its entry's timestamp is written here,
    // so that a barrier with no dispatch after it (at the end of a recording) costs no timestamp.
    if (recording_->barrierPending) {
        recording_->barrierPending = false;
        recording_->kernels.push_back({{std::string(kBarrier), std::string(kBarrier), "", 0, 0}, {}});
        vkCmdWriteTimestamp(cmd, endStage_, recording_->pool.get(), recording_->used + 1);
        ++recording_->used;
    }
    recording_->kernels.push_back({info, {}});
    // One timestamp between two dispatches, not two: the end of one is the start of the next (a timestamp
    // written at the compute stage waits for every earlier command anyway; on lavapipe see endStage_).
    // Timestamps are not free (on lavapipe they wake its rasterizer threads), so this halves the profiler's
    // cost. Only the first dispatch writes its own start, at the compute stage, once every earlier command
    // (a draw included) has finished.
    if (recording_->used == 0) {
        vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, recording_->pool.get(), 0);
    }
}

void Profiler::afterDispatch(VkCommandBuffer cmd, const DispatchInfo&) {
    vkCmdWriteTimestamp(cmd, endStage_, recording_->pool.get(), recording_->used + 1);
    ++recording_->used;
    ++recording_->dispatches;
}

void Profiler::afterBarrier(VkCommandBuffer) {
    // Timed after a dispatch only: not before the first (nothing was timed before it). Barriers with no dispatch
    // between them share an entry.
    if (recording_ && recording_->dispatches > 0) {
        recording_->barrierPending = true;
    }
}

Result<bool> Profiler::collect(std::uint32_t slot) {
    Slot& s = slots_[slot];
    if (s.used == 0) {
        return true;
    }
    const std::uint32_t queries = s.used + 1;     // the first start, then each dispatch's (and barrier's) end
    std::vector<std::uint64_t> data(2 * queries); // (value, availability) per query
    const VkResult r = vkGetQueryPoolResults(
        device_->device(), s.pool.get(), 0, queries, data.size() * sizeof(std::uint64_t), data.data(),
        2 * sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WITH_AVAILABILITY_BIT);
    if (r == VK_NOT_READY) {
        return false;
    }
    VK_TRY(r, "reading timestamps");
    for (std::uint32_t q = 0; q < queries; ++q) {
        if (data[2 * q + 1] == 0) {
            return false;
        }
    }
    s.lastRun.clear();
    const double origin = double(data[0] & validMask_) * periodNs_;
    for (std::uint32_t i = 0; i < s.used; ++i) {
        const std::uint64_t a = data[2 * i] & validMask_, b = data[2 * i + 2] & validMask_;
        const double ns = double((b - a) & validMask_) * periodNs_;
        s.kernels[i].nanoseconds.push_back(ns);
        const double start = double(a) * periodNs_ - origin;
        s.lastRun.push_back({start, start + ns});
    }
    return true;
}

std::vector<KernelStats> Profiler::stats(std::uint32_t slot) const {
    std::vector<KernelStats> out;
    for (const KernelSamples& k : slots_[slot].kernels) {
        KernelStats st;
        st.info = k.info;
        st.samples = k.nanoseconds.size();
        if (!k.nanoseconds.empty()) {
            st.medianNs = median(k.nanoseconds);
            st.minNs = *std::min_element(k.nanoseconds.begin(), k.nanoseconds.end());
            st.maxNs = *std::max_element(k.nanoseconds.begin(), k.nanoseconds.end());
        }
        out.push_back(std::move(st));
    }
    return out;
}

Result<std::vector<double>> profileRecordings(DeviceContext& device, std::uint32_t runs,
                                              const std::function<void(Recorder&)>& record,
                                              const std::function<Result<void>()>& check, std::string_view what) {
    VKFACE_ASSIGN(std::unique_ptr<Profiler> profiler, Profiler::create(device, 64, 1));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device, what));
    std::vector<double> totals; // begin() starts the profiler's entries afresh at each recording
    for (std::uint32_t run = 0; run <= runs; ++run) {
        VKFACE_TRY(device.submitAndWait(
            [&](VkCommandBuffer cmd) {
                profiler->begin(cmd, 0);
                Recorder r(device, cmd, arena, profiler.get());
                record(r);
            },
            what));
        arena.reset();
        VKFACE_ASSIGN(bool ready, profiler->collect(0));
        if (!ready) {
            return makeError(fmt::format("the timestamps of {} were not available after it finished", what));
        }
        if (run == 0) {
            VKFACE_TRY(check());
            continue;
        }
        double total = 0;
        for (const KernelSamples& k : profiler->samples(0)) {
            total += k.nanoseconds.empty() ? 0.0 : k.nanoseconds.back();
        }
        totals.push_back(total);
    }
    return totals;
}

void Profiler::clearSamples() {
    for (Slot& s : slots_) {
        for (KernelSamples& k : s.kernels) {
            k.nanoseconds.clear();
        }
    }
}

} // namespace vkface
