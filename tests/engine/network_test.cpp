#include "engine/network.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_builder.hpp"
#include "tests/support/graph_reference.hpp"
#include "tests/support/ops_harness.hpp"

#include <fmt/format.h>

namespace vkface {
namespace {

using graph::Attribute;
using testing::GraphBuilder;
using Ints = std::vector<std::int64_t>;

class NetworkTest : public testing::DeviceTest {
protected:
    struct Counts {
        std::size_t dispatches = 0, barriers = 0;
    };
    // One network of `g` recorded: its dispatches and barriers.
    Counts recordAlone(const graph::Graph& g) {
        Counts counts;
        auto net = Network::create(device(), g, {});
        EXPECT_TRUE(net) << net.error().message;
        if (net) {
            EXPECT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
                EXPECT_TRUE((*net)->record(r));
                counts = {r.dispatchCount(), r.barrierCount()};
            }));
        }
        return counts;
    }
    // Two networks of `g` on random inputs (from `seed`), each run on its own, then recorded together
    // (Network::recordAll): the together recording's dispatches and barriers; its outputs must equal the
    // separate runs'.
    Counts recordTwoTogether(const graph::Graph& g, std::uint32_t seed) {
        std::vector<std::unique_ptr<Network>> nets;
        std::vector<std::vector<float>> alone;
        Counts counts;
        for (std::uint32_t n = 0; n < 2; ++n) {
            auto net = Network::create(device(), g, {});
            EXPECT_TRUE(net) << net.error().message;
            if (!net) {
                return counts;
            }
            for (std::size_t i = 0; i < (*net)->inputCount(); ++i) {
                const auto x =
                    testing::randomUniform((*net)->input(i).shape.elements(), -1.0f, 1.0f, seed + 10 * n + i);
                EXPECT_TRUE((*net)->setInput((*net)->inputName(i), x));
            }
            EXPECT_TRUE((*net)->run());
            auto y = (*net)->readOutput("out");
            EXPECT_TRUE(y);
            alone.push_back(y ? *y : std::vector<float>{});
            EXPECT_TRUE(const_cast<Tensor&>((*net)->output(0)).poison());
            nets.push_back(std::move(net).value());
        }
        const NetworkRun runs[] = {{nets[0].get(), {}}, {nets[1].get(), {}}};
        EXPECT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
            EXPECT_TRUE(Network::recordAll(r, runs));
            counts = {r.dispatchCount(), r.barrierCount()};
        }));
        for (std::size_t n = 0; n < 2; ++n) {
            auto y = nets[n]->readOutput("out");
            EXPECT_TRUE(y);
            EXPECT_EQ(y ? *y : std::vector<float>{}, alone[n]) << "network " << n;
        }
        return counts;
    }

    // Compiles and runs `g` on random inputs; compares every output with the double-precision interpreter.
    void expectMatchesReference(const graph::Graph& g, std::uint32_t batch, double tolerance,
                                Precision precision = Precision::Fp32) {
        NetworkOptions options;
        options.batch = batch;
        options.precision = precision;
        auto net = Network::create(device(), g, options);
        ASSERT_TRUE(net) << net.error().message;
        std::map<std::string, std::vector<float>> inputs;
        std::uint32_t seed = 500;
        for (std::size_t i = 0; i < (*net)->inputCount(); ++i) {
            const std::string& name = (*net)->inputName(i);
            inputs[name] = testing::randomUniform((*net)->input(i).shape.elements(), -1.0f, 1.0f, seed++);
            ASSERT_TRUE((*net)->setInput(name, inputs[name]));
        }
        for (std::size_t i = 0; i < (*net)->outputCount(); ++i) {
            ASSERT_TRUE(const_cast<Tensor&>((*net)->output(i)).poison());
        }
        auto ran = (*net)->run();
        ASSERT_TRUE(ran) << ran.error().message;
        const auto ref = testing::runGraphReference((*net)->graph(), batch, inputs);
        for (std::size_t i = 0; i < (*net)->outputCount(); ++i) {
            auto y = (*net)->readOutput((*net)->outputName(i));
            ASSERT_TRUE(y);
            SCOPED_TRACE((*net)->outputName(i));
            EXPECT_MATCHES_REFERENCE(*y, ref.at((*net)->outputName(i)), tolerance);
        }
    }
};

std::map<std::string, Attribute> convAttrs(std::int64_t k, Ints pads = {0, 0, 0, 0}) {
    return {{"kernel_shape", Ints{k, k}}, {"pads", pads}, {"strides", Ints{1, 1}}};
}

// Towers of the paper's shape (conv, ReLU, pool, conv, ReLU), flattened, concatenated in the order given, two
// Gemms. A tower whose name ends in "big" reads a 23x27 input, the others 13x15. With `scaleFeatures`, the
// concatenation is doubled (Add to itself) before the first Gemm.
graph::Graph towers(std::uint32_t channels, const std::vector<std::string>& names, bool scaleFeatures = false) {
    GraphBuilder b;
    auto big = [](const std::string& t) { return t.size() >= 3 && t.compare(t.size() - 3, 3, "big") == 0; };
    std::int64_t bigs = 0;
    for (const std::string& t : names) {
        b.input(t, big(t) ? std::vector<std::int64_t>{1, 3, 23, 27} : std::vector<std::int64_t>{1, 3, 13, 15});
        bigs += big(t) ? 1 : 0;
    }
    std::vector<std::string> features;
    for (const std::string& t : names) {
        b.node("Conv", t + ".conv1",
               {t, b.weights(t + ".w1", {channels, 3, 4, 4}, 0.3f), b.weights(t + ".b1", {channels}, 0.1f)},
               {t + ".c1"}, convAttrs(4));
        b.node("Relu", t + ".relu1", {t + ".c1"}, {t + ".r1"});
        b.node("MaxPool", t + ".pool", {t + ".r1"}, {t + ".p"},
               {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
        b.node(
            "Conv", t + ".conv2",
            {t + ".p", b.weights(t + ".w2", {channels, channels, 3, 3}, 0.2f), b.weights(t + ".b2", {channels}, 0.1f)},
            {t + ".c2"}, convAttrs(3));
        b.node("Relu", t + ".relu2", {t + ".c2"}, {t + ".r2"});
        b.node("Flatten", t + ".flatten", {t + ".r2"}, {t + ".f"}, {{"axis", std::int64_t(1)}});
        features.push_back(t + ".f");
    }
    b.node("Concat", "concat", features, {"features"}, {{"axis", std::int64_t(1)}});
    if (scaleFeatures) {
        b.node("Add", "double", {"features", "features"}, {"doubled"});
    }
    // channels * (8*10) features a big tower, channels * (3*4) a small one.
    const std::int64_t k = std::int64_t(channels) * (8 * 10 * bigs + 3 * 4 * (std::int64_t(names.size()) - bigs));
    b.node("Gemm", "fc1",
           {scaleFeatures ? "doubled" : "features", b.weights("fc1.w", {40, k}, 0.05f), b.weights("fc1.b", {40}, 0.1f)},
           {"h1"}, {{"transB", std::int64_t(1)}});
    b.node("Relu", "fc1.relu", {"h1"}, {"h1r"});
    b.node("Gemm", "fc2", {"h1r", b.weights("fc2.w", {40, 9}, 0.2f), b.weights("fc2.b", {9}, 0.1f)}, {"out"});
    b.output("out");
    return b.build();
}

graph::Graph twoTowers(std::uint32_t channels) {
    return towers(channels, {"big", "small"});
}

TEST_F(NetworkTest, TowersMatchTheReferenceAndFuseAndConcatenateInPlace) {
    const graph::Graph g = twoTowers(5);
    expectMatchesReference(g, 1, 1e-5);
    expectMatchesReference(g, 3, 1e-5);
    auto plan = plan::planNetwork(
        [&] {
            graph::Graph v = g;
            EXPECT_TRUE(v.validate());
            return v;
        }(),
        1);
    ASSERT_TRUE(plan) << plan.error().message;
    for (const plan::Step& s : plan->steps) {
        EXPECT_FALSE(s.is("activation")) << s.name << ": every ReLU here follows a Conv or Gemm";
        EXPECT_FALSE(s.is("concat")) << s.name << ": the towers write into the concatenation";
    }
    for (const plan::Step& s : plan->steps) {
        EXPECT_FALSE(s.is("maxpool2d")) << s.name << ": every pool here follows a Conv + ReLU";
    }
    EXPECT_EQ(plan->steps.size(), 2u * 2 + 2) << "per tower conv (+ReLU +pool), conv; then two fully connected";
    EXPECT_EQ(plan->steps.front().fused, "big.relu1,big.pool");
}

// The large- and small-scale towers are independent: their layers interleave in the plan, so that one barrier
// serves a layer of both (in the graph's order each layer needs its own).
TEST_F(NetworkTest, IndependentBranchesShareBarriers) {
    const graph::Graph g = twoTowers(3);
    auto plan = plan::planNetwork(g, 1);
    ASSERT_TRUE(plan) << plan.error().message;
    std::vector<std::string> order;
    for (const plan::Step& s : plan->steps) {
        order.push_back(s.label());
    }
    EXPECT_EQ(order, (std::vector<std::string>{"big.conv1", "small.conv1", "big.conv2", "small.conv2", "fc1", "fc2"}));
    const Counts counts = recordAlone(g);
    EXPECT_EQ(counts.dispatches, 6u);
    EXPECT_EQ(counts.barriers, 4u) << "one first, then before the second convolutions, fc1 and fc2";
    expectMatchesReference(g, 2, 1e-5);
}

// Two networks recorded together, layer by layer: one barrier for each layer of both, the same outputs as each
// recorded on its own.
TEST_F(NetworkTest, NetworksRecordedTogetherShareBarriers) {
    const Counts counts = recordTwoTogether(twoTowers(3), 70);
    EXPECT_EQ(counts.dispatches, 12u);
    EXPECT_EQ(counts.barriers, 4u) << "one first, then before each depth: the second convolutions, fc1, fc2";
}

// The paper's four towers (two frames at two scales), concatenated frame by frame and read by a fully connected
// layer alone. Each scale's two towers share a dispatch that binds the span of their outputs; the concatenation
// puts them side by side (fc1's weight columns follow), so that span holds nothing of the other scale's and the
// second convolutions of both scales need one barrier, not two.
TEST_F(NetworkTest, EqualShapedInputsOfAConcatenationLieSideBySideForTheLayerThatReadsIt) {
    const graph::Graph g = towers(3, {"t.big", "t.small", "tk.big", "tk.small"});
    auto plan = plan::planNetwork(g, 1);
    ASSERT_TRUE(plan) << plan.error().message;
    const plan::Step* fc1 = nullptr;
    for (const plan::Step& s : plan->steps) {
        fc1 = s.name == "fc1" ? &s : fc1;
    }
    ASSERT_NE(fc1, nullptr);
    const std::uint32_t big = 3 * 8 * 10, small = 3 * 3 * 4;
    ASSERT_EQ(fc1->inputOrder.size(), std::size_t(2 * (big + small)));
    EXPECT_EQ(fc1->inputOrder[big], big + small) << "frame t-k's large scale after frame t's";
    EXPECT_EQ(fc1->inputOrder[2 * big], big) << "then frame t's small scale";
    const Counts counts = recordAlone(g);
    EXPECT_EQ(counts.dispatches, 6u) << "each layer of a scale's two towers in one dispatch, then fc1 and fc2";
    EXPECT_EQ(counts.barriers, 4u) << "one first, then before the second convolutions, fc1 and fc2";
    expectMatchesReference(g, 1, 1e-5);
    expectMatchesReference(g, 2, 1e-5);
    // Read by another op first, the concatenation keeps the graph's order.
    auto kept = plan::planNetwork(towers(3, {"t.big", "t.small", "tk.big", "tk.small"}, true), 1);
    ASSERT_TRUE(kept) << kept.error().message;
    for (const plan::Step& s : kept->steps) {
        EXPECT_TRUE(s.inputOrder.empty()) << s.name;
    }
}

// The same towers, their concatenation doubled before fc1 (so kept in the graph's order), in two networks
// recorded together: each scale's merged dispatch binds a span that encloses the other scale's first output, so
// the small scale's second layer needs a barrier after the large scale's. Steps that need one wait for the rest
// of their depth: both networks' large-scale layers, one barrier, both small-scale layers (one barrier fewer
// than each network's pair in turn), and the outputs are those of separate runs.
TEST_F(NetworkTest, StepsThatNeedABarrierWaitForTheRestOfTheirDepth) {
    const Counts counts = recordTwoTogether(towers(3, {"t.big", "t.small", "tk.big", "tk.small"}, true), 90);
    EXPECT_EQ(counts.dispatches, 14u) << "each layer of a scale's two towers in one dispatch, the Add, fc1 and fc2";
    EXPECT_EQ(counts.barriers, 6u) << "one first, before the large and the small second convolutions, the Add, fc1 "
                                      "and fc2 (7 with the networks' second convolutions in turn)";
}

// Towers of the same shapes on different inputs (frame t and frame t-k; a third with the first one's weights):
// each layer of the towers becomes one step whose siblings share its dispatch, with one weight set per distinct
// initializer, and the network computes the same as the graph, and as the plan without merging.
graph::Graph sameShapeTowers() {
    GraphBuilder b;
    const std::vector<std::string> towers = {"t", "tk", "t2"};
    for (const std::string& t : towers) {
        b.input(t, {1, 3, 17, 19});
    }
    std::vector<std::string> features;
    for (const std::string& t : towers) {
        const std::string w = t == "t2" ? "t" : t; // t2 shares t's weights
        if (t != "t2") {
            b.weights(w + ".w1", {6, 3, 4, 4}, 0.3f), b.weights(w + ".b1", {6}, 0.1f);
            b.weights(w + ".w2", {5, 6, 3, 3}, 0.2f), b.weights(w + ".b2", {5}, 0.1f);
        }
        b.node("Conv", t + ".conv1", {t, w + ".w1", w + ".b1"}, {t + ".c1"}, convAttrs(4));
        b.node("Relu", t + ".relu1", {t + ".c1"}, {t + ".r1"});
        b.node("MaxPool", t + ".pool", {t + ".r1"}, {t + ".p"},
               {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
        b.node("Conv", t + ".conv2", {t + ".p", w + ".w2", w + ".b2"}, {t + ".c2"}, convAttrs(3, {1, 1, 1, 1}));
        b.node("Relu", t + ".relu2", {t + ".c2"}, {t + ".r2"});
        b.node("Flatten", t + ".flatten", {t + ".r2"}, {t + ".f"}, {{"axis", std::int64_t(1)}});
        features.push_back(t + ".f");
    }
    b.node("Concat", "concat", features, {"features"}, {{"axis", std::int64_t(1)}});
    const std::int64_t k = 3 * 5 * 7 * 8;
    b.node("Gemm", "fc", {"features", b.weights("fc.w", {11, k}, 0.05f), b.weights("fc.b", {11}, 0.1f)}, {"out"},
           {{"transB", std::int64_t(1)}});
    b.output("out");
    return b.build();
}

TEST_F(NetworkTest, ConvolutionsOfTheSameShapesOnIndependentInputsShareADispatch) {
    graph::Graph g = sameShapeTowers();
    ASSERT_TRUE(g.validate());
    auto plan = plan::planNetwork(g, 1);
    ASSERT_TRUE(plan) << plan.error().message;
    ASSERT_EQ(plan->steps.size(), 3u) << "conv1 of the three towers, conv2 of the three, the fully connected layer";
    for (std::size_t i = 0; i < 2; ++i) {
        const plan::Step& s = plan->steps[i];
        const std::string layer = i == 0 ? "conv1" : "conv2";
        EXPECT_EQ(s.label(), fmt::format("t.{0} + tk.{0} + t2.{0}", layer));
        ASSERT_EQ(s.siblings.size(), 2u);
        EXPECT_EQ(s.weightSets(), 2u) << "t2 uses t's weights";
        EXPECT_EQ(s.weightSet, 0u);
        EXPECT_EQ(s.siblings[0].weightSet, 1u);
        EXPECT_EQ(s.siblings[1].weightSet, 0u);
    }
    auto unmerged = plan::planNetwork(g, 1, false);
    ASSERT_TRUE(unmerged);
    EXPECT_EQ(unmerged->steps.size(), 7u);

    expectMatchesReference(g, 1, 1e-5);
    expectMatchesReference(g, 3, 1e-5);

    // The same results as the network that runs every convolution on its own, to the last bit.
    std::vector<std::vector<float>> outputs;
    for (bool merge : {true, false}) {
        NetworkOptions options;
        options.batch = 2;
        options.mergeSiblings = merge;
        auto net = Network::create(device(), g, options);
        ASSERT_TRUE(net) << net.error().message;
        for (std::size_t i = 0; i < (*net)->inputCount(); ++i) {
            ASSERT_TRUE((*net)->setInput((*net)->inputName(i),
                                         testing::randomUniform((*net)->input(i).shape.elements(), -1, 1, 90 + i)));
        }
        ASSERT_TRUE((*net)->run());
        auto y = (*net)->readOutput("out");
        ASSERT_TRUE(y);
        outputs.push_back(*y);
        EXPECT_EQ((*net)->steps().size(), merge ? 3u : 7u);
    }
    EXPECT_EQ(outputs[0], outputs[1]);
}

// A convolution that reads another's output is not its sibling, even with the same shapes.
TEST_F(NetworkTest, DependentConvolutionsOfTheSameShapesStayApart) {
    GraphBuilder b;
    b.input("x", {1, 4, 9, 9});
    b.node("Conv", "a", {"x", b.weights("wa", {4, 4, 3, 3}, 0.3f)}, {"ya"}, convAttrs(3, {1, 1, 1, 1}));
    b.node("Conv", "b", {"ya", b.weights("wb", {4, 4, 3, 3}, 0.3f)}, {"yb"}, convAttrs(3, {1, 1, 1, 1}));
    b.node("Conv", "c", {"x", b.weights("wc", {4, 4, 3, 3}, 0.3f)}, {"yc"}, convAttrs(3, {1, 1, 1, 1}));
    b.output("yb").output("yc");
    graph::Graph g = b.build();
    expectMatchesReference(g, 2, 1e-5);
    ASSERT_TRUE(g.validate());
    auto plan = plan::planNetwork(g, 1);
    ASSERT_TRUE(plan);
    ASSERT_EQ(plan->steps.size(), 2u);
    EXPECT_EQ(plan->steps[0].label(), "a + c") << "c reads only x, so it joins a";
    EXPECT_EQ(plan->steps[1].label(), "b");
}

// Pools whose windows do not tile the convolution's output, or whose input is read elsewhere too, run on
// their own, and the network still computes the graph.
TEST_F(NetworkTest, PoolsThatCannotFuseRunOnTheirOwn) {
    GraphBuilder b;
    b.input("x", {1, 3, 15, 16});
    b.node("Conv", "conv1", {"x", b.weights("w1", {6, 3, 3, 3}, 0.3f)}, {"c1"}, convAttrs(3));
    b.node("MaxPool", "overlapping", {"c1"}, {"p1"}, {{"kernel_shape", Ints{3, 3}}, {"strides", Ints{2, 2}}});
    b.node("Conv", "conv2", {"p1", b.weights("w2", {5, 6, 2, 2}, 0.3f)}, {"c2"}, convAttrs(2));
    b.node("Relu", "relu2", {"c2"}, {"r2"});
    b.node("MaxPool", "ceil", {"r2"}, {"p2"},
           {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}, {"ceil_mode", std::int64_t(1)}});
    b.node("Conv", "conv3", {"p2", b.weights("w3", {4, 5, 1, 1}, 0.3f)}, {"c3"}, convAttrs(1));
    b.node("MaxPool", "also_read", {"c3"}, {"p3"}, {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
    b.output("p3").output("c3");
    graph::Graph g = b.build();
    expectMatchesReference(g, 2, 1e-5);
    ASSERT_TRUE(g.validate());
    auto plan = plan::planNetwork(g, 2);
    ASSERT_TRUE(plan) << plan.error().message;
    std::size_t pools = 0;
    for (const plan::Step& s : plan->steps) {
        pools += s.is("maxpool2d");
    }
    EXPECT_EQ(pools, 3u) << "an overlapping window, a ceil-mode pool that leaves a part, a pool of a graph output";
}

TEST_F(NetworkTest, Fp16WeightsStayWithinTheirTolerance) {
    expectMatchesReference(twoTowers(4), 2, precisionInfo(Precision::Fp16).relTolerance, Precision::Fp16);
}

TEST_F(NetworkTest, ElementwiseReshapeMatMulAndOutputsThatAreAlsoRead) {
    GraphBuilder b;
    b.input("x", {1, 2, 3, 4}).input("z", {1, 1});
    b.node("Reshape", "reshape", {"x", b.ints("shape", {0, -1})}, {"flat"});
    b.node("MatMul", "matmul", {"flat", b.weights("m", {24, 10}, 0.3f)}, {"mm"});
    b.node("Add", "bias", {"mm", b.weights("bias", {10}, 0.2f)}, {"lin"});
    b.node("Sigmoid", "sig", {"lin"}, {"s"});
    b.node("Mul", "gate", {"s", "z"}, {"gated"});                          // per batch item broadcast
    b.node("Add", "shift", {"gated", b.weights("c", {1}, 1.0f)}, {"y"});   // scalar constant, in place
    b.node("Mul", "scale", {b.weights("per", {1, 10}, 1.0f), "s"}, {"w"}); // constant first, per item
    b.node("Relu", "relu", {"lin"}, {"r"});
    b.node("Identity", "same", {"x"}, {"xcopy"});
    b.output("y").output("w").output("r").output("s").output("xcopy");
    expectMatchesReference(b.build(), 1, 1e-5);
    expectMatchesReference(b.build(), 4, 1e-5);
}

TEST_F(NetworkTest, ArenaIsReusedAlongAChain) {
    GraphBuilder b;
    b.input("x", {1, 8, 20, 20});
    std::string t = "x";
    for (int i = 0; i < 6; ++i) {
        const std::string out = fmt::format("c{}", i);
        b.node("Conv", fmt::format("conv{}", i), {t, b.weights(fmt::format("w{}", i), {8, 8, 3, 3}, 0.2f)}, {out},
               convAttrs(3, {1, 1, 1, 1}));
        t = out;
    }
    b.node("Relu", "last", {t}, {"y"});
    b.output("y");
    graph::Graph g = b.build();
    expectMatchesReference(g, 2, 1e-5);
    ASSERT_TRUE(g.validate());
    auto plan = plan::planNetwork(g, 2);
    ASSERT_TRUE(plan);
    // Six 8x20x20 intermediates alive two at a time need two slots, not six.
    EXPECT_LE(plan->arenaElements, 2u * 2 * 8 * 20 * 20 + 64);
}

TEST_F(NetworkTest, OutputBoundIntoASliceOfACallerBuffer) {
    graph::Graph g = twoTowers(3);
    auto net = Network::create(device(), g, {});
    ASSERT_TRUE(net) << net.error().message;
    std::map<std::string, std::vector<float>> inputs;
    for (std::size_t i = 0; i < 2; ++i) {
        inputs[(*net)->inputName(i)] = testing::randomUniform((*net)->input(i).shape.elements(), -1, 1, 7 + i);
        ASSERT_TRUE((*net)->setInput((*net)->inputName(i), inputs[(*net)->inputName(i)]));
    }
    std::vector<float> sentinel(20, -3.0f);
    Tensor wide = testing::makeTensor(device(), {1, 20, 1, 1}, sentinel);
    const NetworkBinding binding{"out", wide.view().features(11, 9)};
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { ASSERT_TRUE((*net)->record(r, {&binding, 1})); }));
    const auto y = testing::download(wide);
    const auto ref = testing::runGraphReference((*net)->graph(), 1, inputs);
    std::vector<float> got(y.begin() + 11, y.end());
    EXPECT_MATCHES_REFERENCE(got, ref.at("out"), 1e-5);
    for (int i = 0; i < 11; ++i) {
        EXPECT_EQ(y[i], -3.0f);
    }
    const NetworkBinding wrong{"out", wide.view().features(0, 5)};
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        auto bad = (*net)->record(r, {&wrong, 1});
        ASSERT_FALSE(bad);
        EXPECT_NE(bad.error().message.find("needs 1x9x1x1"), std::string::npos) << bad.error().message;
    }));
}

TEST_F(NetworkTest, MemoryStaysConstantOverManyRuns) {
    auto net = Network::create(device(), twoTowers(2), {});
    ASSERT_TRUE(net);
    ASSERT_TRUE((*net)->run());
    const MemoryStats before = device().memoryStats();
    for (int i = 0; i < 200; ++i) {
        ASSERT_TRUE((*net)->run());
    }
    EXPECT_EQ(device().memoryStats().currentBytes, before.currentBytes);
    EXPECT_EQ(device().memoryStats().allocations, before.allocations);
    EXPECT_GT((*net)->memory().weights, 0u);
    EXPECT_GT((*net)->memory().activations, 0u);
}

struct BadGraph {
    std::string name;
    std::function<graph::Graph()> make;
    std::string message;
};

class NetworkErrors : public testing::DeviceTest, public ::testing::WithParamInterface<BadGraph> {};

TEST_P(NetworkErrors, AreClearAndNameTheNode) {
    auto net = Network::create(device(), GetParam().make(), {});
    ASSERT_FALSE(net);
    EXPECT_NE(net.error().message.find(GetParam().message), std::string::npos) << net.error().message;
}

std::vector<BadGraph> badGraphs() {
    std::vector<BadGraph> v;
    v.push_back({"unsupported_op",
                 [] {
                     GraphBuilder b;
                     b.input("x", {1, 4}).node("Softmax", "probabilities", {"x"}, {"y"}).output("y");
                     return b.build();
                 },
                 "node 'probabilities': the op 'Softmax' is not supported"});
    v.push_back(
        {"grouped_conv",
         [] {
             GraphBuilder b;
             b.input("x", {1, 4, 8, 8});
             b.node("Conv", "depthwise", {"x", b.weights("w", {4, 1, 3, 3}, 1)}, {"y"}, {{"group", std::int64_t(4)}});
             return b.output("y").build();
         },
         "group=4"});
    v.push_back({"gemm_shape_mismatch",
                 [] {
                     GraphBuilder b;
                     b.input("x", {1, 7});
                     b.node("Gemm", "fc", {"x", b.weights("w", {5, 6}, 1)}, {"y"}, {{"transB", std::int64_t(1)}});
                     return b.output("y").build();
                 },
                 "node 'fc' (Gemm): weights [5x6] (transB=1) do not fit 7 input features"});
    v.push_back({"undefined_input",
                 [] {
                     GraphBuilder b;
                     b.input("x", {1, 4}).node("Relu", "r", {"nothing"}, {"y"}).output("y");
                     return b.build();
                 },
                 "reads 'nothing', which nothing defines"});
    v.push_back({"nan_weight",
                 [] {
                     GraphBuilder b;
                     b.input("x", {1, 2});
                     b.node("MatMul", "mm", {"x", b.weights("w", {2, 2}, 1)}, {"y"});
                     b.graph().initializers["w"].values[3] = std::nanf("");
                     return b.output("y").build();
                 },
                 "weights 'w' contain a non-finite value"});
    v.push_back({"concat_axis",
                 [] {
                     GraphBuilder b;
                     b.input("x", {1, 2, 3, 3}).node("Concat", "cat", {"x", "x"}, {"y"}, {{"axis", std::int64_t(2)}});
                     return b.output("y").build();
                 },
                 "axis 2 is not supported"});
    return v;
}

INSTANTIATE_TEST_SUITE_P(Graphs, NetworkErrors, ::testing::ValuesIn(badGraphs()),
                         [](const auto& p) { return p.param.name; });

} // namespace
} // namespace vkface
