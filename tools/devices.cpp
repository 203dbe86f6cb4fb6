#include "tools/commands.hpp"

#include <fmt/format.h>

namespace vkface::tools {

namespace {

void setupDevices(CLI::App& cmd, GlobalOptions& global) {
    cmd.description("Show the Vulkan device vkface picks, with its features and limits");
    cmd.callback([&global] {
        std::unique_ptr<DeviceContext> device = openDevice(global);
        if (!device) {
            return;
        }
        const DeviceFeatures& f = device->features();
        const DeviceLimits& l = device->limits();
        fmt::print("device: {}\n", device->describe());
        fmt::print("features: fp16 arithmetic {}, subgroup arithmetic {}, timestamps {}\n",
                   f.fp16Arithmetic ? "yes" : "no", f.subgroupArithmetic ? "yes" : "no", f.timestamps ? "yes" : "no");
        fmt::print("limits: storage buffer range {:.0f} MiB, shared memory {} KiB, subgroup {}, device memory "
                   "{:.0f} MiB\n",
                   l.maxStorageBufferRange / 1048576.0, l.maxComputeSharedMemorySize / 1024, l.subgroupSize,
                   l.deviceLocalHeapBytes / 1048576.0);
        fmt::print("pipeline cache: {}\n", device->cacheDir().string());
    });
}

} // namespace

VKFACE_COMMAND(devices, setupDevices);

} // namespace vkface::tools
