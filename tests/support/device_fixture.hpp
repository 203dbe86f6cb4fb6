// The test suite's Vulkan device: one DeviceContext per test binary, on lavapipe in CI (or whatever
// VKFACE_DEVICE selects), with the Khronos validation layer and synchronization validation on. Every
// validation warning or error fails the test during which it arrived.
#pragma once

#include "engine/device.hpp"

#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

namespace vkface::testing {

// Collected validation messages, shared by the device's callback and the fixtures.
class ValidationLog {
public:
    void add(const ValidationMessage& m);
    std::size_t size() const;
    std::string since(std::size_t start) const;

private:
    mutable std::mutex mutex_;
    std::vector<std::string> messages_;
};

ValidationLog& validationLog();
// Options for test devices: validation with synchronization checks, messages to validationLog(),
// a pipeline cache under the build folder.
DeviceOptions testDeviceOptions();
// The binary's shared device; the first call creates it (and fails the test if there is none).
DeviceContext& testDevice();

class DeviceTest : public ::testing::Test {
protected:
    void SetUp() override;
    void TearDown() override;
    DeviceContext& device() { return testDevice(); }

private:
    std::size_t messagesAtStart_ = 0;
};

} // namespace vkface::testing
