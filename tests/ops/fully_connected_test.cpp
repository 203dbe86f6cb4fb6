#include "engine/ops/fully_connected.hpp"

#include "tests/support/cpu_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface {
namespace {

using ops::FullyConnected;
using ops::FullyConnectedConfig;
using ops::FullyConnectedTiling;

struct FcCase {
    std::string name;
    std::uint32_t in, out, batch;
    bool relu = false;
    bool bias = true;
    std::uint32_t chunkGroups = 0; // output groups per chunk of weights; 0: the device's largest binding
    FullyConnectedTiling tiling{.kSteps = 0,
                                .words = 0,
                                .batchTile = 0,
                                .subgroupReduce = false,
                                .texelWeights = false,
                                .texelInput = false}; // kSteps 0: the op's own choice
    int onePass = -1; // 0 or 1: the case is meant to take two dispatches or one; -1: either
};

// The reference uses the fp32 weights, so the precision's tolerance covers the rounding of the stored weights.
testing::OpOutcome runFullyConnected(DeviceContext& device, const FcCase& tc, Precision precision) {
    FullyConnectedConfig c;
    c.inFeatures = tc.in, c.outFeatures = tc.out, c.relu = tc.relu, c.precision = precision, c.maxBatch = tc.batch;
    if (tc.chunkGroups) {
        c.maxChunkBytes = tc.chunkGroups * ops::fullyConnectedGroupBytes(c, tc.tiling, device);
    }
    const auto x = testing::randomUniform(std::size_t(tc.batch) * tc.in, -1.0f, 1.0f, 41);
    const auto w = testing::randomUniform(std::size_t(tc.in) * tc.out, -0.1f, 0.1f, 42);
    const auto b = tc.bias ? testing::randomUniform(tc.out, -0.5f, 0.5f, 43) : std::vector<float>{};
    auto op = tc.tiling.kSteps ? FullyConnected::create(device, c, tc.tiling, tc.name)
                               : FullyConnected::create(device, c, tc.name);
    if (!op) {
        return testing::failedSetup(op.error().message);
    }
    if (tc.tiling.kSteps) {
        EXPECT_EQ(op->tiling().texelWeights, tc.tiling.texelWeights) << "the case is meant to test that weight path";
        EXPECT_EQ(op->tiling().texelInput, tc.tiling.texelInput) << "the case is meant to test that input path";
        EXPECT_EQ(op->tiling().fusedSum, tc.tiling.fusedSum);
        EXPECT_EQ(op->tiling().unrollSteps, tc.tiling.unrollSteps);
        EXPECT_EQ(op->tiling().vec4Input, tc.tiling.vec4Input) << "the case is meant to test that input path";
    }
    if (tc.onePass >= 0) {
        EXPECT_EQ(op->onePass(), tc.onePass == 1) << "the case is meant to test one pass or two";
    }
    EXPECT_TRUE(op->upload(w, b));
    if (tc.chunkGroups) {
        EXPECT_GT(op->chunkCount(), 1u) << "the case is meant to split the weights";
    }
    const testing::OpInput inputs[] = {{{tc.batch, tc.in, 1, 1}, x}};
    const Shape outputs[] = {{tc.batch, tc.out, 1, 1}};
    auto got = testing::runOp(device, inputs, outputs, [&](Recorder& r, auto i, auto o) { op->record(r, i[0], o[0]); });
    return {std::move(got[0]), testing::fullyConnectedReference(tc.in, tc.out, tc.relu, tc.batch, x, w, b),
            std::nullopt};
}

using FullyConnectedTest = testing::OpTest<FcCase>;

TEST_P(FullyConnectedTest, MatchesReference) {
    expectMatches(runFullyConnected(device(), config(), precision()));
}

std::vector<FcCase> cases() {
    std::vector<FcCase> v;
    v.push_back({"gemv_odd", 1001, 57, 1, true});
    v.push_back({"gemm_batch5", 127, 13, 5});
    v.push_back({"gemm_batch13_relu", 333, 50, 13, true});
    v.push_back({"no_bias", 77, 9, 2, false, false});
    v.push_back({"tiny", 1, 1, 1});
    v.push_back({"paper_fc2", 1000, 1000, 1, true});
    // Past what one subgroup covers on lavapipe (1024): 128 features a lane, unrolled, in quads (the last
    // slice partly past the input), batch 1 and a batch tile; an odd count takes its features one by one.
    v.push_back({"rule_past_one_subgroup", 1540, 45, 1, true});
    v.push_back({"rule_past_one_subgroup_batch4", 1540, 45, 4, true});
    v.push_back({"rule_past_one_subgroup_odd", 1539, 45, 2, true});
    // Three output groups per chunk.
    v.push_back({"split_by_outputs", 129, 61, 3, true, true, 3,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true}});
    v.push_back({"split_by_outputs_storage", 129, 61, 3, true, true, 3,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = false,
                                      .texelInput = false}});
    // One pass: one invocation covers every input feature (any device), and the split across one
    // subgroup's lanes; then partial sums (more slices than a subgroup) added up by a second dispatch, and by
    // the last workgroups in the same dispatch.
    v.push_back({"one_pass_one_lane", 301, 23, 3, true, true, 0,
                 FullyConnectedTiling{.kSteps = 301,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = false,
                                      .texelWeights = true,
                                      .texelInput = true},
                 1});
    v.push_back({"one_pass_one_lane_storage", 301, 23, 3, true, true, 0,
                 FullyConnectedTiling{.kSteps = 301,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = false,
                                      .texelWeights = false,
                                      .texelInput = false},
                 1});
    v.push_back({"two_passes_small_groups", 301, 23, 2, true, true, 0,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = false,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 8,
                                      .fusedSum = false},
                 0});
    v.push_back({"fused_sum_small_groups", 301, 23, 2, true, true, 0,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = false,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 8,
                                      .fusedSum = true},
                 1});
    v.push_back({"fused_sum_subgroups", 3001, 37, 3, true, true, 0,
                 FullyConnectedTiling{.kSteps = 8,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 16,
                                      .fusedSum = true},
                 1});
    // Workgroups smaller than a subgroup: no subgroup sums, and the weights in blocks of that many slices rather
    // than a subgroup's (fully_connected.comp LANE_BLOCK).
    v.push_back({"workgroup_below_subgroup", 301, 23, 2, true, true, 0,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 4,
                                      .fusedSum = true},
                 1});
    // The steps' loop unrolled (as the paper's first layer is): with texel fetches and subgroup sums, with
    // storage-buffer loads and a batch tile, and with the input features not a multiple of the steps.
    v.push_back({"unrolled_steps", 301, 23, 5, true, true, 0,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 2,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = true}});
    v.push_back({"unrolled_steps_batch_tile", 301, 23, 5, true, true, 0,
                 FullyConnectedTiling{.kSteps = 7,
                                      .words = 1,
                                      .batchTile = 3,
                                      .subgroupReduce = false,
                                      .texelWeights = false,
                                      .texelInput = false,
                                      .workgroupSize = 0,
                                      .fusedSum = false,
                                      .unrollSteps = true}});
    v.push_back({"unrolled_steps_one_lane", 45, 19, 2, false, true, 0,
                 FullyConnectedTiling{.kSteps = 64,
                                      .words = 3,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = true},
                 1});
    // The input four features a fetch (the paper's first layer): unrolled, with a batch tile, looped, and with
    // more steps than the input has features.
    v.push_back({"quad_input", 316, 23, 5, true, true, 0,
                 FullyConnectedTiling{.kSteps = 16,
                                      .words = 2,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = true,
                                      .vec4Input = true}});
    v.push_back({"quad_input_batch_tile", 316, 23, 5, true, true, 0,
                 FullyConnectedTiling{.kSteps = 8,
                                      .words = 1,
                                      .batchTile = 3,
                                      .subgroupReduce = false,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = true,
                                      .vec4Input = true}});
    v.push_back({"quad_input_looped", 316, 23, 3, true, true, 0,
                 FullyConnectedTiling{.kSteps = 12,
                                      .words = 1,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = false,
                                      .vec4Input = true}});
    v.push_back({"quad_input_one_lane", 44, 19, 2, false, true, 0,
                 FullyConnectedTiling{.kSteps = 64,
                                      .words = 3,
                                      .batchTile = 1,
                                      .subgroupReduce = true,
                                      .texelWeights = true,
                                      .texelInput = true,
                                      .workgroupSize = 0,
                                      .fusedSum = true,
                                      .unrollSteps = true,
                                      .vec4Input = true},
                 1});
    for (std::uint32_t steps : {1u, 5u, 16u}) {
        for (std::uint32_t words : {1u, 3u}) {
            for (std::uint32_t bt : {1u, 3u}) {
                for (bool reduce : {false, true}) {
                    // Weights through texel fetches or storage-buffer loads: both with every other choice; the
                    // partial sums added up in the same dispatch or a second one.
                    const bool texel = bt == 1, fused = words == 1;
                    v.push_back(
                        {fmt::format("tiling_s{}_w{}_b{}_{}_{}{}", steps, words, bt, reduce ? "subgroup" : "plain",
                                     texel ? "texel" : "storage", fused ? "" : "_two_passes"),
                         301, 23, 5, true, true, 0,
                         FullyConnectedTiling{.kSteps = steps,
                                              .words = words,
                                              .batchTile = bt,
                                              .subgroupReduce = reduce,
                                              .texelWeights = texel,
                                              .texelInput = texel,
                                              .workgroupSize = 0,
                                              .fusedSum = fused}});
                }
            }
        }
    }
    return v;
}

std::vector<testing::OpCase<FcCase>> opCases() {
    std::vector<testing::OpCase<FcCase>> v;
    for (const FcCase& c : cases()) {
        v.push_back({c.name, c});
    }
    return v;
}

VKFACE_OP_CASES(FullyConnectedTest, opCases(), Precision::Fp32, Precision::Fp16, Precision::Int8);

class FullyConnectedLarge : public testing::DeviceTest {};

// The rule's tiling, on whatever device runs the test, for layers on both sides of what one subgroup covers
// and of the unrolled quads (the paper's fc1 and fc2 shapes among them): valid for the device, and its outputs
// match the reference.
TEST_F(FullyConnectedLarge, DefaultTilingIsValidAndMatchesTheReference) {
    const std::uint32_t subgroup = device().limits().subgroupSize;
    for (Precision precision : {Precision::Fp32, Precision::Fp16, Precision::Int8}) {
        for (const auto& [in, batch] :
             {std::pair{1000u, 1u}, std::pair{1539u, 2u}, std::pair{3528u, 1u}, std::pair{3528u, 5u}}) {
            SCOPED_TRACE(fmt::format("{} inputs, batch {}, {}", in, batch, precisionInfo(precision).name));
            const FullyConnectedConfig c{
                .inFeatures = in, .outFeatures = 7, .relu = true, .precision = precision, .maxBatch = batch};
            auto op = FullyConnected::create(device(), c, "fc");
            ASSERT_TRUE(op) << op.error().message;
            const FullyConnectedTiling& t = op->tiling();
            EXPECT_GT(t.kSteps, 0u);
            EXPECT_GT(t.words, 0u);
            EXPECT_GE(t.batchTile, 1u);
            EXPECT_LE(t.workgroupSize, device().limits().maxComputeWorkGroupInvocations);
            if (t.subgroupReduce) {
                EXPECT_EQ(t.workgroupSize % subgroup, 0u) << "a subgroup sum needs whole subgroups";
            }
            if (t.vec4Input) {
                EXPECT_TRUE(t.texelInput && in % 4 == 0 && t.kSteps % 4 == 0);
            }
            const auto x = testing::randomUniform(std::size_t(batch) * in, -1.0f, 1.0f, 81);
            const auto w = testing::randomUniform(std::size_t(in) * 7, -0.1f, 0.1f, 82);
            const auto b = testing::randomUniform(7, -0.5f, 0.5f, 83);
            ASSERT_TRUE(op->upload(w, b));
            auto input = testing::makeTensor(device(), {batch, in, 1, 1}, x);
            auto output = testing::makePoisoned(device(), {batch, 7, 1, 1});
            ASSERT_TRUE(
                testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
            EXPECT_MATCHES_REFERENCE(testing::download(output),
                                     testing::fullyConnectedReference(in, 7, true, batch, x, w, b),
                                     precisionInfo(precision).relTolerance);
        }
    }
}

// Lanes past the last slice of input features do a whole share of the work and a workgroup costs about two
// lanes more, so the default workgroup is one (a multiple of the subgroup up to the default size) that costs no
// more lanes than any other, on any subgroup size.
TEST_F(FullyConnectedLarge, DefaultWorkgroupCostsTheFewestLanes) {
    const std::uint32_t subgroup = device().limits().subgroupSize;
    for (std::uint32_t in : {37632u, 18816u, 7056u, 3528u, 1200u}) { // the networks' first layers, and a small one
        SCOPED_TRACE(in);
        const FullyConnectedConfig c{.inFeatures = in, .outFeatures = 1000, .precision = Precision::Int8};
        const FullyConnectedTiling t = ops::fullyConnectedTiling(c, device());
        const std::uint32_t slices = (in + t.kSteps - 1) / t.kSteps;
        auto cost = [&](std::uint32_t wg) {
            const std::uint32_t groups = (slices + wg - 1) / wg;
            return groups * wg + 2 * groups;
        };
        ASSERT_GT(t.workgroupSize, 0u);
        for (std::uint32_t wg = VKFACE_WG_FC; wg >= subgroup && wg % subgroup == 0; wg /= 2) {
            EXPECT_LE(cost(t.workgroupSize), cost(wg)) << "a workgroup of " << wg << " costs fewer lanes";
        }
    }
}

// A layer that reads its input four features a fetch, given input views that start, or whose items start,
// off a 16-byte boundary (a slice of a wider tensor): those come feature by feature, with the same weights.
TEST_F(FullyConnectedLarge, QuadInputReadsUnalignedViews) {
    FullyConnectedConfig c;
    c.inFeatures = 316, c.outFeatures = 37, c.maxBatch = 3, c.relu = true, c.precision = Precision::Fp16;
    const auto w = testing::randomUniform(std::size_t(c.inFeatures) * c.outFeatures, -0.1f, 0.1f, 72);
    const auto b = testing::randomUniform(c.outFeatures, -0.5f, 0.5f, 73);
    auto op = FullyConnected::create(device(), c,
                                     FullyConnectedTiling{.kSteps = 16,
                                                          .words = 2,
                                                          .batchTile = 1,
                                                          .subgroupReduce = true,
                                                          .texelWeights = true,
                                                          .texelInput = true,
                                                          .workgroupSize = 0,
                                                          .fusedSum = true,
                                                          .unrollSteps = true,
                                                          .vec4Input = true},
                                     "fc");
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(op->tiling().vec4Input);
    ASSERT_TRUE(op->upload(w, b));
    // (width, first feature): offset and stride both unaligned, both off by two, and both aligned.
    for (const auto& [width, first] : {std::pair{317u, 1u}, std::pair{318u, 2u}, std::pair{324u, 4u}}) {
        SCOPED_TRACE(fmt::format("input features {} - {} of {}", first, first + c.inFeatures - 1, width));
        const auto wide = testing::randomUniform(std::size_t(3) * width, -1.0f, 1.0f, 71 + width);
        std::vector<float> x;
        for (std::uint32_t n = 0; n < 3; ++n) {
            x.insert(x.end(), wide.begin() + n * width + first, wide.begin() + n * width + first + c.inFeatures);
        }
        auto input = testing::makeTensor(device(), {3, width, 1, 1}, wide);
        auto output = testing::makePoisoned(device(), {3, c.outFeatures, 1, 1});
        ASSERT_TRUE(testing::runRecorded(
            device(), [&](Recorder& r) { op->record(r, input.view().features(first, c.inFeatures), output.view()); }));
        EXPECT_MATCHES_REFERENCE(testing::download(output),
                                 testing::fullyConnectedReference(c.inFeatures, c.outFeatures, true, 3, x, w, b),
                                 precisionInfo(c.precision).relTolerance);
    }
}

// The paper network's first layer: 37632 inputs (two frames' towers at two scales) to 1000 outputs.
// In fp32 its weights are 150 MB, more than one storage-buffer binding on lavapipe (128 MiB), so they split.
TEST_F(FullyConnectedLarge, PaperFirstLayerSplitsAcrossBindings) {
    FullyConnectedConfig c;
    c.inFeatures = 37632, c.outFeatures = 1000, c.relu = true;
    const auto x = testing::randomUniform(c.inFeatures, 0.0f, 1.0f, 51);
    const auto w = testing::randomUniform(std::size_t(c.inFeatures) * c.outFeatures, -0.01f, 0.01f, 52);
    const auto b = testing::randomUniform(c.outFeatures, -0.1f, 0.1f, 53);
    auto op = FullyConnected::create(device(), c, "fc1");
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(op->upload(w, b));
    if (device().limits().maxStorageBufferRange < std::uint64_t(c.inFeatures) * c.outFeatures * 4) {
        EXPECT_GE(op->chunkCount(), 2u);
    }
    auto input = testing::makeTensor(device(), {1, c.inFeatures, 1, 1}, x);
    auto output = testing::makePoisoned(device(), {1, c.outFeatures, 1, 1});
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    EXPECT_MATCHES_REFERENCE(testing::download(output),
                             testing::fullyConnectedReference(c.inFeatures, c.outFeatures, true, 1, x, w, b), 1e-5);
}

TEST_F(FullyConnectedLarge, WritesIntoASliceOfAWiderOutput) {
    // The gate's input is 50 mouth weights and the eye network's 7 sit beside them in one 57-wide buffer.
    FullyConnectedConfig c;
    c.inFeatures = 31, c.outFeatures = 7, c.maxBatch = 3;
    const auto x = testing::randomUniform(3 * 31, -1.0f, 1.0f, 61);
    const auto w = testing::randomUniform(31 * 7, -1.0f, 1.0f, 62);
    auto op = FullyConnected::create(device(), c, "eye fc");
    ASSERT_TRUE(op);
    ASSERT_TRUE(op->upload(w, {}));
    auto input = testing::makeTensor(device(), {3, 31, 1, 1}, x);
    std::vector<float> sentinel(3 * 57, 7.0f);
    auto wide = testing::makeTensor(device(), {3, 57, 1, 1}, sentinel);
    ASSERT_TRUE(
        testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), wide.view().features(50, 7)); }));
    const auto y = testing::download(wide);
    const auto ref = testing::fullyConnectedReference(31, 7, false, 3, x, w, {});
    std::vector<float> got;
    for (std::uint32_t n = 0; n < 3; ++n) {
        for (std::uint32_t i = 0; i < 57; ++i) {
            if (i < 50) {
                ASSERT_EQ(y[n * 57 + i], 7.0f) << "wrote outside its slice";
            } else {
                got.push_back(y[n * 57 + i]);
            }
        }
    }
    EXPECT_MATCHES_REFERENCE(got, ref, 1e-5);
}

} // namespace
} // namespace vkface
