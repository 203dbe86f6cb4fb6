#include "tests/support/device_fixture.hpp"

#include <cstdio>
#include <cstdlib>
#include <dlfcn.h>
#include <memory>

namespace vkface::testing {

void ValidationLog::add(const ValidationMessage& m) {
    std::lock_guard lock(mutex_);
    messages_.push_back(m.text);
    std::fprintf(stderr, "validation: %s\n", m.text.c_str());
}

std::size_t ValidationLog::size() const {
    std::lock_guard lock(mutex_);
    return messages_.size();
}

std::string ValidationLog::since(std::size_t start) const {
    std::lock_guard lock(mutex_);
    std::string out;
    for (std::size_t i = start; i < messages_.size(); ++i) {
        out += "  " + messages_[i] + "\n";
    }
    return out;
}

ValidationLog& validationLog() {
    static ValidationLog log;
    return log;
}

DeviceOptions testDeviceOptions() {
    DeviceOptions options;
    options.applicationName = "vkface tests";
    options.validation = Validation::Synchronization;
    options.onValidationMessage = [](const ValidationMessage& m) { validationLog().add(m); };
    if (const char* dir = std::getenv("VKFACE_TEST_CACHE_DIR")) {
        options.pipelineCacheDir = dir;
    }
    return options;
}

namespace {

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer reports process-lifetime allocations of lavapipe's LLVM and of the validation layer after
// the loader has unloaded them, with no module name for the suppressions (tests/lsan.supp) to match.
// Keeping both loaded for the life of the process lets the report name them.
[[maybe_unused]] const bool kDriversPinned = [] {
    for (const char* library : {"libvulkan_lvp.so", "libVkLayer_khronos_validation.so"}) {
        dlopen(library, RTLD_NOW | RTLD_NODELETE);
    }
    return true;
}();
#endif

std::unique_ptr<DeviceContext>& sharedDevice() {
    static std::unique_ptr<DeviceContext> device;
    return device;
}

class DeviceEnvironment : public ::testing::Environment {
public:
    void TearDown() override { sharedDevice().reset(); }
};

[[maybe_unused]] ::testing::Environment* const kEnvironment =
    ::testing::AddGlobalTestEnvironment(new DeviceEnvironment);
} // namespace

DeviceContext& testDevice() {
    std::unique_ptr<DeviceContext>& device = sharedDevice();
    if (!device) {
        Result<std::unique_ptr<DeviceContext>> created = DeviceContext::create(testDeviceOptions());
        if (!created) {
            std::fprintf(stderr, "vkface tests: no Vulkan device: %s\n", created.error().message.c_str());
            std::abort();
        }
        device = std::move(created).value();
    }
    return *device;
}

void DeviceTest::SetUp() {
    testDevice();
    messagesAtStart_ = validationLog().size();
}

void DeviceTest::TearDown() {
    EXPECT_EQ(validationLog().size(), messagesAtStart_) << "validation messages during this test:\n"
                                                        << validationLog().since(messagesAtStart_);
}

} // namespace vkface::testing
