#include "engine/roofline.hpp"

#include "core/files.hpp"
#include "engine/profiler.hpp"
#include "kernels/config.h"

#include <algorithm>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>

namespace vkface {

namespace {

constexpr std::uint32_t kFmaIterations = 4096;
constexpr std::uint32_t kFmaGroups = 512;
constexpr std::uint32_t kReadLoads = 8;
constexpr std::uint64_t kReadBytes = 64ull << 20;

// The median time of `dispatch` over `runs` runs, after a checked one (profileRecordings).
Result<double> timeKernel(DeviceContext& device, std::uint32_t runs, const std::function<void(Recorder&)>& dispatch,
                          const std::function<Result<void>()>& check) {
    VKFACE_ASSIGN(std::vector<double> ns, profileRecordings(device, runs, dispatch, check, "a roofline microkernel"));
    return median(ns);
}

Result<void> expectAll(DeviceContext& device, const Buffer& out, std::uint64_t count, float expected,
                       const char* what) {
    std::vector<float> values(count);
    VKFACE_TRY(downloadBytes(device, out, 0, std::as_writable_bytes(std::span(values))));
    for (std::uint64_t i = 0; i < count; ++i) {
        if (values[i] != expected) {
            return makeError(fmt::format("the {} microkernel computed {} at {}, not {}: the device gives wrong "
                                         "results",
                                         what, values[i], i, expected));
        }
    }
    return {};
}

Result<double> measureFma(DeviceContext& device, bool fp16, std::uint32_t runs) {
    const std::string kernel = fp16 ? "roofline_fma_f16" : "roofline_fma";
    VKFACE_ASSIGN(ComputePipeline pipeline,
                  ComputePipeline::create(
                      device, {.kernel = kernel,
                               .constants = kernels::RooflineFmaConstants{.ITERATIONS = kFmaIterations}.values(),
                               .bindings = {BindingKind::StorageBuffer},
                               .pushBytes = sizeof(kernels::RooflineParams),
                               .name = kernel}));
    const std::uint64_t invocations = std::uint64_t(kFmaGroups) * VKFACE_WG_ROOFLINE;
    VKFACE_ASSIGN(Buffer out, Buffer::create(device, invocations * 4, kStorageUsage, MemoryUse::Device, kernel));
    // acc = 0.5 acc + 0.5 converges to exactly 1 in either precision; 8 vec4 accumulators sum to 32.
    const kernels::RooflineParams params{0.5f, 0.5f, 0, 0};
    const std::uint64_t flops = invocations * kFmaIterations * 8 * 4 * 2;
    VKFACE_ASSIGN(
        double ns,
        timeKernel(
            device, runs,
            [&](Recorder& r) {
                const BufferBinding b[] = {bind(out)};
                r.dispatch(pipeline, b, params, Groups{kFmaGroups, 1, 1}, {kernel, kernel, "", flops, invocations * 4});
            },
            [&] { return expectAll(device, out, invocations, 32.0f, kernel.c_str()); }));
    return double(flops) / ns;
}

// One workgroup doing one round of the multiply-add kernel: what a dispatch costs before any work.
Result<double> measureDispatch(DeviceContext& device, std::uint32_t runs) {
    const std::string kernel = "roofline_fma (one workgroup)";
    VKFACE_ASSIGN(ComputePipeline pipeline,
                  ComputePipeline::create(device, {.kernel = "roofline_fma",
                                                   .constants = kernels::RooflineFmaConstants{.ITERATIONS = 1}.values(),
                                                   .bindings = {BindingKind::StorageBuffer},
                                                   .pushBytes = sizeof(kernels::RooflineParams),
                                                   .name = kernel}));
    constexpr std::uint64_t invocations = VKFACE_WG_ROOFLINE;
    VKFACE_ASSIGN(Buffer out, Buffer::create(device, invocations * 4, kStorageUsage, MemoryUse::Device, kernel));
    // One round of acc = 0.5 acc + 0.5 from 0: 8 vec4 accumulators of 0.5 sum to 16.
    const kernels::RooflineParams params{0.5f, 0.5f, 0, 0};
    VKFACE_ASSIGN(double ns, timeKernel(
                                 device, std::max<std::uint32_t>(runs, 21),
                                 [&](Recorder& r) {
                                     const BufferBinding b[] = {bind(out)};
                                     r.dispatch(pipeline, b, params, Groups{1, 1, 1},
                                                {kernel, "roofline_fma", "", invocations * 8 * 4 * 2, invocations * 4});
                                 },
                                 [&] { return expectAll(device, out, invocations, 16.0f, kernel.c_str()); }));
    return ns / 1e3;
}

Result<double> measureRead(DeviceContext& device, std::uint32_t runs, bool texel) {
    const std::string kernel = texel ? "roofline_read (texels)" : "roofline_read";
    // Blocks of a subgroup's lanes (see roofline_read.comp); the invocations below are a multiple of any such.
    const std::uint32_t laneBlock = std::clamp<std::uint32_t>(device.limits().subgroupSize, 1, VKFACE_WG_ROOFLINE);
    const kernels::RooflineReadConstants constants{.LOADS = kReadLoads, .TEXEL = texel, .LANE_BLOCK = laneBlock};
    using enum BindingKind;
    VKFACE_ASSIGN(ComputePipeline pipeline,
                  ComputePipeline::create(device, {.kernel = "roofline_read",
                                                   .constants = constants.values(),
                                                   .bindings = {StorageBuffer, StorageBuffer, UniformTexelBuffer},
                                                   .pushBytes = sizeof(kernels::RooflineParams),
                                                   .name = kernel}));
    const std::uint32_t invocations =
        static_cast<std::uint32_t>(std::min<std::uint64_t>(kReadBytes, device.limits().maxStorageBufferRange) / 16 /
                                   kReadLoads / laneBlock * laneBlock);
    const std::uint64_t bytes = std::uint64_t(invocations) * kReadLoads * 16;
    VKFACE_ASSIGN(Buffer in, Buffer::create(device, bytes, kStorageUsage, MemoryUse::Device, "roofline input"));
    // The texel binding is declared either way; reading storage buffers, it views a placeholder.
    VKFACE_ASSIGN(Buffer placeholder,
                  Buffer::create(device, 16, kStorageUsage, MemoryUse::Device, "roofline placeholder"));
    VKFACE_ASSIGN(TexelView texels,
                  TexelView::create(device, texel ? in : placeholder, VK_FORMAT_R32G32B32A32_SFLOAT, "roofline input"));
    VKFACE_ASSIGN(Buffer out, Buffer::create(device, std::uint64_t(invocations) * 4, kStorageUsage, MemoryUse::Device,
                                             "roofline sums"));
    VKFACE_TRY(fillWords(device, in, 0, bytes, 0x3f800000u)); // 1.0f
    const kernels::RooflineParams params{0, 0, kReadLoads, invocations};
    VKFACE_ASSIGN(double ns,
                  timeKernel(
                      device, runs,
                      [&](Recorder& r) {
                          const BufferBinding b[] = {bind(in), bind(out), bind(texels)};
                          r.dispatch(pipeline, b, params, groupsFor(invocations, VKFACE_WG_ROOFLINE),
                                     {kernel, "roofline_read", "", 0, bytes});
                      },
                      [&] { return expectAll(device, out, invocations, 4.0f * kReadLoads, kernel.c_str()); }));
    return double(bytes) / ns;
}

// The best of the read microkernel's medians on kReadBuffers buffers allocated one after another. On lavapipe in
// the project's virtual machines one buffer in three or so read at half the rate of the others, for the whole
// of its life (17 against 33 GB/s through texels; with Linux's transparent huge pages on for all memory,
// nearly none did: 4 KiB pages cost TLB misses there): the peak is the rate the memory gives when nothing
// else gets in the way.
constexpr int kReadBuffers = 3;
Result<double> bestRead(DeviceContext& device, std::uint32_t runs, bool texel) {
    double best = 0;
    for (int i = 0; i < kReadBuffers; ++i) {
        VKFACE_ASSIGN(double rate, measureRead(device, runs, texel));
        best = std::max(best, rate);
    }
    return best;
}

std::filesystem::path cachePath(const DeviceContext& device) {
    if (device.cacheDir() == "none") {
        return {};
    }
    return device.cacheDir() / ("roofline-" + device.cacheKey() + ".json");
}

} // namespace

double Roofline::attainableGflops(std::uint64_t flops, std::uint64_t bytes, bool fp16) const {
    const double peak = fp16 && fp16Gflops > 0 ? fp16Gflops : fp32Gflops;
    if (bytes == 0) {
        return peak;
    }
    return std::min(peak, double(flops) / double(bytes) * readGBps);
}

Result<Roofline> measureRoofline(DeviceContext& device, std::uint32_t runs) {
    Roofline r;
    VKFACE_ASSIGN(r.fp32Gflops, measureFma(device, false, runs));
    if (device.features().fp16Arithmetic) {
        VKFACE_ASSIGN(r.fp16Gflops, measureFma(device, true, runs));
    }
    VKFACE_ASSIGN(r.storageReadGBps, bestRead(device, runs, false));
    // A device whose texel buffers are too small to hold the test data (the spec allows 64 K texels) is not
    // measured that way: its kernels read large weights from storage buffers anyway.
    if (TexelView::fits(device, std::min<std::uint64_t>(kReadBytes, device.limits().maxStorageBufferRange))) {
        VKFACE_ASSIGN(r.texelReadGBps, bestRead(device, runs, true));
    }
    r.readGBps = std::max(r.storageReadGBps, r.texelReadGBps);
    VKFACE_ASSIGN(r.dispatchUs, measureDispatch(device, runs));
    return r;
}

namespace {

void saveRoofline(const DeviceContext& device, const std::filesystem::path& path, const Roofline& r) {
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    // A cache that cannot be written costs only a new measurement next time.
    (void)replaceFile(path, nlohmann::json{{"device", device.describe()},
                                           {"fp32_gflops", r.fp32Gflops},
                                           {"fp16_gflops", r.fp16Gflops},
                                           {"storage_read_gbps", r.storageReadGBps},
                                           {"texel_read_gbps", r.texelReadGBps},
                                           {"dispatch_us", r.dispatchUs}}
                                .dump(2));
}

} // namespace

Result<Roofline> deviceRoofline(DeviceContext& device, bool remeasure) {
    return deviceRoofline(device, cachePath(device), remeasure);
}

Result<Roofline> deviceRoofline(DeviceContext& device, const std::filesystem::path& path, bool remeasure) {
    if (!remeasure && !path.empty()) {
        std::ifstream in(path);
        if (in) {
            try {
                const nlohmann::json j = nlohmann::json::parse(in);
                Roofline r;
                r.fp32Gflops = j.at("fp32_gflops").get<double>();
                r.fp16Gflops = j.at("fp16_gflops").get<double>();
                r.storageReadGBps = j.at("storage_read_gbps").get<double>();
                r.texelReadGBps = j.at("texel_read_gbps").get<double>();
                r.readGBps = std::max(r.storageReadGBps, r.texelReadGBps);
                r.dispatchUs = j.value("dispatch_us", 0.0);
                r.fromCache = true;
                if (r.fp32Gflops > 0 && r.readGBps > 0) {
                    if (r.dispatchUs <= 0) {
                        // A cache from before the dispatch was measured keeps its figures and gains that one.
                        VKFACE_ASSIGN(r.dispatchUs, measureDispatch(device, 5));
                        saveRoofline(device, path, r);
                    }
                    return r;
                }
            } catch (const nlohmann::json::exception&) {
                // A damaged cache is measured again.
            }
        }
    }
    VKFACE_ASSIGN(Roofline r, measureRoofline(device));
    if (!path.empty()) {
        saveRoofline(device, path, r);
    }
    return r;
}

} // namespace vkface
