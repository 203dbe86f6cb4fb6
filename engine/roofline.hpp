// The device's roofline, measured by vkface itself with microkernels that check their results: the peak
// multiply-add rate (fp32, and fp16 where the device has fp16 arithmetic) and the read bandwidth of
// coalesced loads, through storage buffers and through uniform texel buffers (the kernels read their weights
// either way; on lavapipe texel fetches are vector gathers and far faster). Cached per device in the cache folder,
// since it takes a second or two.
#pragma once

#include "engine/device.hpp"

namespace vkface {

struct Roofline {
    double fp32Gflops = 0;      // GFLOP/s, counting a multiply-add as 2
    double fp16Gflops = 0;      // 0 when the device has no fp16 arithmetic
    double readGBps = 0;        // GB/s (1e9 bytes): the faster of the two ways below
    double storageReadGBps = 0; // vec4 loads from a storage buffer
    double texelReadGBps = 0;   // vec4 fetches from a uniform texel buffer
    bool fromCache = false;

    // The attainable rate for a kernel doing `flops` over `bytes`: min(peak, intensity * bandwidth).
    double attainableGflops(std::uint64_t flops, std::uint64_t bytes, bool fp16 = false) const;
};

// Reads the cached figures for this device, or measures (and caches) them. `remeasure` ignores the cache.
Result<Roofline> deviceRoofline(DeviceContext& device, bool remeasure = false);
// Always measures; `runs` timed repetitions of each microkernel, the median kept.
Result<Roofline> measureRoofline(DeviceContext& device, std::uint32_t runs = 5);

} // namespace vkface
