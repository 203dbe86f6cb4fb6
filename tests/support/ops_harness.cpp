#include "tests/support/ops_harness.hpp"

#include <cstdio>
#include <cstdlib>
#include <gtest/gtest.h>

namespace vkface::testing {

namespace {
template <class T>
T orDie(Result<T> r, const char* what) {
    if (!r) {
        std::fprintf(stderr, "%s: %s\n", what, r.error().message.c_str());
        std::abort();
    }
    return std::move(r).value();
}
} // namespace

Tensor makeTensor(DeviceContext& device, Shape shape, std::span<const float> values) {
    Tensor t = orDie(Tensor::create(device, {shape}, "test input"), "creating a test tensor");
    Result<void> up = t.upload(values);
    if (!up) {
        std::fprintf(stderr, "uploading a test tensor: %s\n", up.error().message.c_str());
        std::abort();
    }
    return t;
}

Tensor makePoisoned(DeviceContext& device, Shape shape) {
    Tensor t = orDie(Tensor::create(device, {shape}, "test output"), "creating a test tensor");
    Result<void> p = t.poison();
    if (!p) {
        std::fprintf(stderr, "poisoning a test tensor: %s\n", p.error().message.c_str());
        std::abort();
    }
    return t;
}

std::vector<float> download(const Tensor& tensor) {
    return orDie(tensor.download(), "downloading a test tensor");
}

bool runRecorded(DeviceContext& device, const std::function<void(Recorder&)>& record) {
    Result<DescriptorArena> arena = DescriptorArena::create(device, "test");
    if (!arena) {
        ADD_FAILURE() << arena.error().message;
        return false;
    }
    Result<void> recorded;
    Result<void> run = device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            Recorder recorder(device, cmd, *arena);
            record(recorder);
            recorded = recorder.finish();
        },
        "a test");
    if (!recorded) {
        ADD_FAILURE() << recorded.error().message;
        return false;
    }
    if (!run) {
        ADD_FAILURE() << run.error().message;
        return false;
    }
    return true;
}

OpOutcome failedSetup(const std::string& why) {
    ADD_FAILURE() << why;
    return {};
}

void expectOutcome(const OpOutcome& outcome, Precision precision) {
    const double tolerance = outcome.tolerance.value_or(precisionInfo(precision).relTolerance);
    const Comparison cmp = compare(outcome.output, outcome.reference);
    EXPECT_TRUE(cmp.passed(tolerance)) << precisionInfo(precision).name << ", tolerance " << tolerance << ": "
                                       << cmp.describe(outcome.output, outcome.reference);
}

std::vector<std::vector<float>> runOp(DeviceContext& device, std::span<const OpInput> inputs,
                                      std::span<const Shape> outputs, const OpRecording& record) {
    std::vector<Tensor> in, out;
    std::vector<TensorView> inViews, outViews;
    for (const OpInput& t : inputs) {
        in.push_back(makeTensor(device, t.shape, t.values));
        inViews.push_back(in.back().view());
    }
    for (const Shape& s : outputs) {
        out.push_back(makePoisoned(device, s));
        outViews.push_back(out.back().view());
    }
    std::vector<std::vector<float>> values(outputs.size());
    if (runRecorded(device, [&](Recorder& r) { record(r, inViews, outViews); })) {
        for (std::size_t i = 0; i < out.size(); ++i) {
            values[i] = download(out[i]);
        }
    }
    return values;
}

} // namespace vkface::testing
