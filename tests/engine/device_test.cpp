#include "engine/device.hpp"
#include "engine/memory.hpp"
#include "engine/pipeline.hpp"
#include "tests/support/device_fixture.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>

namespace vkface {
namespace {

using testing::DeviceTest;

TEST_F(DeviceTest, DescribesTheDeviceAndItsLimits) {
    EXPECT_FALSE(device().describe().empty());
    EXPECT_GE(device().limits().maxStorageBufferRange, 1u << 27);
    EXPECT_GT(device().limits().subgroupSize, 0u);
    EXPECT_NE(device().validation(), Validation::Off);
}

TEST_F(DeviceTest, AllocationsAreCountedAndReturned) {
    const MemoryStats before = device().memoryStats();
    {
        auto a = Buffer::create(device(), 1 << 20, kStorageUsage, MemoryUse::Device, "counted");
        ASSERT_TRUE(a) << a.error().message;
        EXPECT_GE(device().memoryStats().currentBytes, before.currentBytes + (1 << 20));
        Buffer moved = std::move(a).value();
        EXPECT_EQ(device().memoryStats().allocations, before.allocations + 1);
    }
    EXPECT_EQ(device().memoryStats().currentBytes, before.currentBytes);
    EXPECT_EQ(device().memoryStats().allocations, before.allocations);
}

TEST_F(DeviceTest, AllocationLargerThanTheDeviceIsAClearError) {
    const VkDeviceSize huge = device().limits().deviceLocalHeapBytes + (1ull << 30);
    auto b = Buffer::create(device(), huge, kStorageUsage, MemoryUse::Device, "too big");
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().vkResult, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    EXPECT_NE(b.error().message.find("'too big'"), std::string::npos) << b.error().message;
    EXPECT_NE(b.error().message.find("out of memory"), std::string::npos) << b.error().message;
}

TEST_F(DeviceTest, SplitBufferChunksFitOneBindingAndEndOnWholeUnits) {
    // A 1000-byte unit and a 4500-byte chunk limit: chunks of 4000 bytes, the last one shorter.
    auto split = SplitBuffer::create(device(), 13'000, 1000, kStorageUsage, MemoryUse::Device, "split", 4500);
    ASSERT_TRUE(split) << split.error().message;
    ASSERT_EQ(split->chunkCount(), 4u);
    EXPECT_EQ(split->chunk(0).size(), 4000u);
    EXPECT_EQ(split->chunkOffset(1), 4000u);
    EXPECT_EQ(split->chunk(3).size(), 1000u);
    auto impossible =
        SplitBuffer::create(device(), 10'000, 5000, kStorageUsage, MemoryUse::Device, "unsplittable", 4500);
    ASSERT_FALSE(impossible);
    EXPECT_NE(impossible.error().message.find("cannot be split"), std::string::npos);
}

TEST_F(DeviceTest, SplitBufferBeyondTheStorageBufferRange) {
    // The real case: more than maxStorageBufferRange (128 MiB on lavapipe) in one logical buffer.
    const VkDeviceSize range = device().limits().maxStorageBufferRange;
    auto split = SplitBuffer::create(device(), range + (16 << 20), 1 << 20, kStorageUsage, MemoryUse::Device,
                                     "bigger than one binding");
    ASSERT_TRUE(split) << split.error().message;
    EXPECT_EQ(split->chunkCount(), 2u);
    for (std::size_t i = 0; i < split->chunkCount(); ++i) {
        EXPECT_LE(split->chunk(i).size(), range);
    }
}

TEST_F(DeviceTest, UploadAndDownloadRoundTrip) {
    auto b = Buffer::create(device(), 4096, kStorageUsage, MemoryUse::Device, "round trip");
    ASSERT_TRUE(b) << b.error().message;
    std::vector<std::uint32_t> words(1024);
    for (std::uint32_t i = 0; i < words.size(); ++i) {
        words[i] = i * 2654435761u;
    }
    ASSERT_TRUE(uploadBytes(device(), *b, 0, std::as_bytes(std::span(words))));
    std::vector<std::uint32_t> back(1000);
    ASSERT_TRUE(downloadBytes(device(), *b, 96, std::as_writable_bytes(std::span(back))));
    for (std::size_t i = 0; i < back.size(); ++i) {
        ASSERT_EQ(back[i], words[i + 24]);
    }
}

TEST_F(DeviceTest, BadShaderBinaryIsAClearError) {
    const std::vector<std::uint32_t> notSpirv = {1, 2, 3, 4, 5, 6, 7, 8};
    auto a = ComputePipeline::createFromSpirv(device(), notSpirv, {.kernel = "bad", .name = "garbage"});
    ASSERT_FALSE(a);
    EXPECT_NE(a.error().message.find("not SPIR-V"), std::string::npos) << a.error().message;

    // A real header followed by nonsense.
    std::vector<std::uint32_t> truncated = {0x07230203u, 0x00010500u, 0, 20, 0, 0x00020011u};
    auto b = ComputePipeline::createFromSpirv(device(), truncated, {.kernel = "bad", .name = "truncated"});
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().message.find("not valid SPIR-V"), std::string::npos) << b.error().message;

    EXPECT_FALSE(ComputePipeline::create(device(), {.kernel = "no_such_kernel", .name = "missing"}));
}

// The host's description of a kernel is checked against the kernel's SPIR-V: each way of getting it wrong fails
// at creation, naming the kernel and what differs.
TEST_F(DeviceTest, MismatchedKernelInterfaceIsCaughtWithTheKernelsName) {
    using enum BindingKind;
    const kernels::ActivationConstants constants{.ACT_COUNT = 16, .ACT_KIND = 0};
    const PipelineDesc good{.kernel = "activation",
                            .constants = constants.values(),
                            .bindings = {StorageBuffer, StorageBuffer},
                            .pushBytes = sizeof(kernels::ActivationParams),
                            .name = "contract test"};
    ASSERT_TRUE(ComputePipeline::create(device(), good));

    auto expectCaught = [&](PipelineDesc desc, const std::string& what) {
        auto p = ComputePipeline::create(device(), desc);
        ASSERT_FALSE(p) << what;
        EXPECT_NE(p.error().message.find("kernel 'activation'"), std::string::npos) << p.error().message;
        EXPECT_NE(p.error().message.find(what), std::string::npos) << p.error().message;
    };
    PipelineDesc shifted = good; // ids off by one, as a hand-kept list that lost an entry would be
    shifted.constants = {kernels::SpecValue::of(1, "ACT_COUNT", 16u), kernels::SpecValue::of(2, "ACT_KIND", 0u)};
    expectCaught(shifted, "specialization constant 0 (uint) is not set by the host");
    PipelineDesc missing = good;
    missing.constants.pop_back();
    expectCaught(missing, "specialization constant 1 (uint) is not set by the host");
    PipelineDesc wrongType = good;
    wrongType.constants[0] = kernels::SpecValue::of(0, "ACT_COUNT", true);
    expectCaught(wrongType, "constant 0 (ACT_COUNT) is a uint in the shader; the host passes a bool");
    PipelineDesc twice = good;
    twice.constants.push_back(twice.constants[0]);
    expectCaught(twice, "sets specialization constant 0 twice");
    PipelineDesc fewer = good;
    fewer.bindings.pop_back();
    expectCaught(fewer, "binding 1 (a storage buffer) is missing from the host's 1 bindings");
    PipelineDesc more = good;
    more.bindings.push_back(StorageBuffer);
    expectCaught(more, "declares binding 2 (a storage buffer), which the shader does not have");
    PipelineDesc texel = good;
    texel.bindings[1] = UniformTexelBuffer;
    expectCaught(texel, "binding 1 is a storage buffer in the shader; the host declares a uniform texel buffer");
}

TEST_F(DeviceTest, OneTimeSubmissionRuns) {
    auto b = Buffer::create(device(), 256, kStorageUsage, MemoryUse::Device, "fill");
    ASSERT_TRUE(b);
    ASSERT_TRUE(fillWords(device(), *b, 0, 256, 0xdeadbeefu));
    std::vector<std::uint32_t> back(64);
    ASSERT_TRUE(downloadBytes(device(), *b, 0, std::as_writable_bytes(std::span(back))));
    for (std::uint32_t w : back) {
        ASSERT_EQ(w, 0xdeadbeefu);
    }
}

// Contexts of their own: these change options the shared device cannot.

TEST(DeviceContextTest, MemoryBudgetTurnsExcessIntoOutOfMemory) {
    DeviceOptions options = testing::testDeviceOptions();
    options.memoryBudgetBytes = 4 << 20;
    auto device = DeviceContext::create(options);
    ASSERT_TRUE(device) << device.error().message;
    auto fits = Buffer::create(**device, 2 << 20, kStorageUsage, MemoryUse::Device, "fits");
    ASSERT_TRUE(fits) << fits.error().message;
    auto over = Buffer::create(**device, 3 << 20, kStorageUsage, MemoryUse::Device, "over budget");
    ASSERT_FALSE(over);
    EXPECT_EQ(over.error().vkResult, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    EXPECT_NE(over.error().message.find("budget"), std::string::npos);
    // The failed allocation returned what it reserved.
    EXPECT_EQ((*device)->memoryStats().allocations, 1u);
    EXPECT_EQ((*device)->validationMessageCount(), 0u);
}

TEST(DeviceContextTest, MissingLoaderIsAClearError) {
    DeviceOptions options = testing::testDeviceOptions();
    options.loaderPath = "/nonexistent/libvulkan.so.1";
    auto device = DeviceContext::create(options);
    ASSERT_FALSE(device);
    EXPECT_NE(device.error().message.find("install libvulkan1"), std::string::npos) << device.error().message;
}

TEST(DeviceContextTest, UnknownDeviceSelectorListsDevices) {
    DeviceOptions options = testing::testDeviceOptions();
    options.deviceSelector = "no-such-gpu-anywhere";
    auto device = DeviceContext::create(options);
    ASSERT_FALSE(device);
    EXPECT_NE(device.error().message.find("'no-such-gpu-anywhere'"), std::string::npos) << device.error().message;
    EXPECT_NE(device.error().message.find("0: "), std::string::npos) << device.error().message;
}

TEST(DeviceContextTest, WithoutFp16TheFeatureIsReportedMissing) {
    DeviceOptions options = testing::testDeviceOptions();
    options.enableFp16 = false;
    auto device = DeviceContext::create(options);
    ASSERT_TRUE(device) << device.error().message;
    EXPECT_FALSE((*device)->features().fp16Arithmetic);
}

// A second submission path: its own queue (where the device has a second one) or its own device on the same
// physical device; work made through it runs through it; one at a time, and never from a second path itself.
TEST(DeviceContextTest, SecondPathWorksBesideTheFirst) {
    DeviceOptions options = testing::testDeviceOptions();
    options.secondQueue = true;
    auto device = DeviceContext::create(options);
    ASSERT_TRUE(device) << device.error().message;
    DeviceContext& first = **device;
    EXPECT_FALSE(first.secondPath());
    {
        auto second = first.openSecondPath();
        ASSERT_TRUE(second) << second.error().message;
        DeviceContext& path = **second;
        EXPECT_EQ(path.secondPath(), first.hasSecondQueue() ? SecondPath::Queue : SecondPath::Device);
        if (path.secondPath() == SecondPath::Device) {
            EXPECT_NE(path.device(), first.device());
        } else {
            EXPECT_EQ(path.device(), first.device());
            EXPECT_NE(path.queue(), first.queue());
        }
        EXPECT_EQ(path.physicalDevice(), first.physicalDevice());
        EXPECT_EQ(path.describe(), first.describe());
        EXPECT_FALSE(path.adopted());
        auto a = Buffer::create(first, 256, kStorageUsage, MemoryUse::Device, "first");
        auto b = Buffer::create(path, 256, kStorageUsage, MemoryUse::Device, "second");
        ASSERT_TRUE(a && b);
        ASSERT_TRUE(fillWords(first, *a, 0, 256, 0x11111111u));
        ASSERT_TRUE(fillWords(path, *b, 0, 256, 0x22222222u));
        std::vector<std::uint32_t> back(64);
        ASSERT_TRUE(downloadBytes(path, *b, 0, std::as_writable_bytes(std::span(back))));
        EXPECT_EQ(back, std::vector<std::uint32_t>(64, 0x22222222u));
        ASSERT_TRUE(downloadBytes(first, *a, 0, std::as_writable_bytes(std::span(back))));
        EXPECT_EQ(back, std::vector<std::uint32_t>(64, 0x11111111u));

        auto again = first.openSecondPath();
        ASSERT_FALSE(again);
        EXPECT_NE(again.error().message.find("already"), std::string::npos) << again.error().message;
        auto nested = path.openSecondPath();
        ASSERT_FALSE(nested);
        EXPECT_NE(nested.error().message.find("from the first"), std::string::npos) << nested.error().message;
        // Both devices' validation messages come through the first context's messenger.
        EXPECT_EQ(path.validationMessageCount(), first.validationMessageCount());
    }
    // Closed, it can be opened again.
    auto reopened = first.openSecondPath();
    ASSERT_TRUE(reopened) << reopened.error().message;
    reopened.value().reset();
    EXPECT_EQ(first.validationMessageCount(), 0u);
}

TEST(DeviceContextTest, PipelineCachePersistsBetweenRuns) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vkface-cache-test";
    std::filesystem::remove_all(dir);
    DeviceOptions options = testing::testDeviceOptions();
    options.pipelineCacheDir = dir;
    std::string key;
    {
        auto device = DeviceContext::create(options);
        ASSERT_TRUE(device) << device.error().message;
        auto p =
            ComputePipeline::create(**device, {.kernel = "activation",
                                               .constants = kernels::ActivationConstants{.ACT_COUNT = 16}.values(),
                                               .bindings = {BindingKind::StorageBuffer, BindingKind::StorageBuffer},
                                               .pushBytes = 20,
                                               .name = "cache test"});
        ASSERT_TRUE(p) << p.error().message;
        key = (*device)->cacheKey();
    }
    const std::filesystem::path file = dir / ("pipelines-" + key + ".bin");
    ASSERT_TRUE(std::filesystem::exists(file));
    // Lavapipe keeps no pipeline binaries, so its cache may be the header alone; the header must be whole.
    ASSERT_GE(std::filesystem::file_size(file), sizeof(VkPipelineCacheHeaderVersionOne));
    VkPipelineCacheHeaderVersionOne header{};
    std::ifstream(file, std::ios::binary).read(reinterpret_cast<char*>(&header), sizeof(header));
    EXPECT_EQ(header.headerVersion, VK_PIPELINE_CACHE_HEADER_VERSION_ONE);
    // A torn or foreign cache file is ignored, not passed to the driver.
    { std::ofstream(file, std::ios::binary | std::ios::trunc) << "not a pipeline cache"; }
    auto again = DeviceContext::create(options);
    ASSERT_TRUE(again) << again.error().message;
    EXPECT_EQ((*again)->validationMessageCount(), 0u);
    again.value().reset();
    std::filesystem::remove_all(dir);
}

} // namespace
} // namespace vkface

namespace vkface {
namespace {

// The suite's guarantee that "no validation messages" means something: a deliberate misuse is reported.
TEST(ValidationLayer, ReportsMisuseToTheMessenger) {
    std::vector<std::string> messages;
    DeviceOptions options = testing::testDeviceOptions();
    options.onValidationMessage = [&](const ValidationMessage& m) { messages.push_back(m.text); };
    auto device = DeviceContext::create(options);
    ASSERT_TRUE(device) << device.error().message;
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = 0; // invalid: a buffer must have a size
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    const VkResult r = vkCreateBuffer((*device)->device(), &info, nullptr, &buffer);
    if (r == VK_SUCCESS && buffer != VK_NULL_HANDLE) {
        vkDestroyBuffer((*device)->device(), buffer, nullptr);
    }
    ASSERT_FALSE(messages.empty());
    EXPECT_NE(messages.front().find("size"), std::string::npos) << messages.front();
    EXPECT_EQ((*device)->validationMessageCount(), messages.size());
}

} // namespace
} // namespace vkface

#include "engine/ops/activation.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

// Synchronization validation is on: a kernel reading what the previous one wrote, with no barrier between
// them, is reported as a hazard.
TEST(ValidationLayer, ReportsAMissingBarrier) {
    std::vector<std::string> messages;
    DeviceOptions options = testing::testDeviceOptions();
    options.onValidationMessage = [&](const ValidationMessage& m) { messages.push_back(m.text); };
    auto created = DeviceContext::create(options);
    ASSERT_TRUE(created) << created.error().message;
    DeviceContext& device = **created;
    auto relu = ops::Activation::create(device, ops::ActivationKind::Relu, 64, "relu");
    ASSERT_TRUE(relu);
    const std::vector<float> x(64, 1.0f);
    Tensor a = testing::makeTensor(device, {1, 64, 1, 1}, x);
    Tensor b = testing::makeTensor(device, {1, 64, 1, 1}, x);
    Tensor c = testing::makeTensor(device, {1, 64, 1, 1}, x);
    ASSERT_TRUE(testing::runRecorded(device, [&](Recorder& r) {
        relu->record(r, a.view(), b.view());
        relu->record(r, b.view(), c.view()); // reads b with no barrier after the write
    }));
    ASSERT_FALSE(messages.empty()) << "synchronization validation did not report the hazard";
    EXPECT_NE(messages.front().find("HAZARD"), std::string::npos) << messages.front();
}

} // namespace
} // namespace vkface
