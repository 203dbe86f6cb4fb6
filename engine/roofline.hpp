// The device's roofline, measured by vkface itself with microkernels that check their results: the peak
// multiply-add rate (fp32, and fp16 where the device has fp16 arithmetic) and the read bandwidth of
// coalesced loads, through storage buffers and through uniform texel buffers (the kernels read their weights
// either way; lavapipe fetches a 16-byte texel with one vector load per lane and loads storage buffers lane by
// lane in a loop, so texels are far faster there), and the time of a dispatch that does almost nothing, the
// fixed cost every kernel pays. Cached per device in the cache folder, since it takes a second or two.
#pragma once

#include "engine/device.hpp"

#include <filesystem>

namespace vkface {

struct Roofline {
    double fp32Gflops = 0;      // GFLOP/s, counting a multiply-add as 2
    double fp16Gflops = 0;      // 0 when the device has no fp16 arithmetic
    double readGBps = 0;        // GB/s (1e9 bytes): the faster of the two ways below
    double storageReadGBps = 0; // vec4 loads from a storage buffer
    double texelReadGBps = 0;   // vec4 fetches from a uniform texel buffer
    // Microseconds, timed like any kernel (timestamps around it): one workgroup of one multiply-add round.
    // lavapipe wakes its worker threads for each dispatch; a GPU starts a workgroup in a few microseconds.
    double dispatchUs = 0;
    bool fromCache = false;

    // The attainable rate for a kernel doing `flops` over `bytes`: min(peak, intensity * bandwidth).
    double attainableGflops(std::uint64_t flops, std::uint64_t bytes, bool fp16 = false) const;
};

// Reads the cached figures for this device, or measures (and caches) them. `remeasure` ignores the cache.
Result<Roofline> deviceRoofline(DeviceContext& device, bool remeasure = false);
// The same with the cache in `cacheFile` (empty: none). A cache written before the dispatch was measured keeps
// its figures and gains that one; a damaged one is measured again.
Result<Roofline> deviceRoofline(DeviceContext& device, const std::filesystem::path& cacheFile, bool remeasure);
// Always measures; `runs` timed repetitions of each microkernel (at least 21 of the dispatch's, which is short
// and noisy), the median kept; the read figures are the best median over three buffers (roofline.cpp).
Result<Roofline> measureRoofline(DeviceContext& device, std::uint32_t runs = 5);

} // namespace vkface
