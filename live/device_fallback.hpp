// The device `vkface run` computes and renders on: the one asked for (--device, VKFACE_DEVICE, else the best),
// or, when that one cannot be used or is lost mid-run, lavapipe (Mesa's CPU driver), which every machine
// with Mesa has. Falling back is always said, with the reason.
#pragma once

#include "engine/device.hpp"

#include <memory>
#include <optional>
#include <string>

namespace vkface::live {

struct OpenedDevice {
    std::unique_ptr<DeviceContext> device;
    std::optional<std::string> fallback; // why the device asked for was not used; empty when it was
};

// The selector that picks lavapipe: its devices are named "llvmpipe (LLVM ...)".
constexpr const char* kLavapipeSelector = "llvmpipe";

bool isLavapipe(const DeviceContext& device);
bool isDeviceLost(const Error& error);

// Opens the device `options` ask for; if that fails, opens lavapipe and says why in `fallback`. An error
// only when lavapipe cannot be opened either (it names both failures).
Result<OpenedDevice> openDeviceWithFallback(const DeviceOptions& options);

} // namespace vkface::live
