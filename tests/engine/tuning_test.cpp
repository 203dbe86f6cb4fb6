#include "core/files.hpp"
#include "engine/network.hpp"
#include "engine/profiler.hpp"
#include "engine/recorded_commands.hpp"
#include "engine/tuning.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_builder.hpp"
#include "tests/support/graph_reference.hpp"
#include "tests/support/temp_dir.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

namespace vkface {
namespace {

using Ints = std::vector<std::int64_t>;

// A convolution with a fused ReLU and pool, and a fully connected layer wide enough to leave partial sums.
graph::Graph smallNet() {
    testing::GraphBuilder b;
    b.input("x", {1, 3, 21, 23});
    b.node("Conv", "conv", {"x", b.weights("w", {5, 3, 3, 3}, 0.3f)}, {"c"}, {{"kernel_shape", Ints{3, 3}}});
    b.node("Relu", "relu", {"c"}, {"r"});
    b.node("MaxPool", "pool", {"r"}, {"p"}, {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
    b.node("Flatten", "flatten", {"p"}, {"f"});
    b.node("Gemm", "fc", {"f", b.weights("fw", {7, 5 * 9 * 10}, 0.1f)}, {"y"}, {{"transB", std::int64_t(1)}});
    b.output("y");
    return b.build();
}

ops::Conv2dConfig convConfig() {
    ops::Conv2dConfig c;
    c.inChannels = 3, c.inHeight = 17, c.inWidth = 19, c.outChannels = 6;
    c.kernelH = c.kernelW = 3;
    c.relu = true;
    c.poolH = c.poolW = 2;
    c.weightSets = 2;
    return c;
}

ops::FullyConnectedConfig fcConfig() {
    ops::FullyConnectedConfig f;
    f.inFeatures = 301, f.outFeatures = 37, f.relu = true, f.precision = Precision::Int8;
    return f;
}

TEST(TuningKey, NamesEveryShapeAndOptionThatReachesTheKernel) {
    const TunableLayer conv{"a", convConfig(), 2, 1};
    EXPECT_EQ(tuningKey(conv), tuningKey({"another name", convConfig(), 2, 1}));
    EXPECT_NE(tuningKey(conv), tuningKey({"a", convConfig(), 1, 1}));
    EXPECT_NE(tuningKey(conv), tuningKey({"a", convConfig(), 2, 3}));
    ops::Conv2dConfig wider = convConfig();
    wider.inWidth += 1;
    EXPECT_NE(tuningKey(conv), tuningKey({"a", wider, 2, 1}));
    ops::Conv2dConfig half = convConfig();
    half.precision = Precision::Fp16;
    EXPECT_NE(tuningKey(conv), tuningKey({"a", half, 2, 1}));

    const TunableLayer fc{"fc", fcConfig(), 1, 1};
    ops::FullyConnectedConfig batched = fcConfig();
    batched.maxBatch = 4;
    EXPECT_NE(tuningKey(fc), tuningKey({"fc", batched, 1, 4}));
    ops::FullyConnectedConfig noRelu = fcConfig();
    noRelu.relu = false;
    EXPECT_NE(tuningKey(fc), tuningKey({"fc", noRelu, 1, 1}));
    EXPECT_NE(tuningKey(fc), tuningKey(conv));
}

class TuningTest : public testing::DeviceTest {};

TEST_F(TuningTest, SavedTuningsLoadBackForTheirShapesOnly) {
    testing::TempDir dir;
    ops::Conv2dTiling conv;
    conv.outputsPerRow = 6, conv.channelVec4s = 2, conv.workgroupSize = 32, conv.unrollRows = true;
    conv.texelInput = false;
    ops::FullyConnectedTiling fc;
    fc.kSteps = 24, fc.words = 1, fc.batchTile = 2, fc.fusedSum = false, fc.vec4Input = true, fc.workgroupSize = 16;
    Tunings t;
    t.entries[tuningKey({"conv", convConfig(), 2, 1})] = {conv, 10.5, 20.25};
    t.entries[tuningKey({"fc", fcConfig(), 1, 1})] = {fc, 3.0, 4.0};
    ASSERT_TRUE(saveTunings(device(), t, dir / "t.json"));

    auto loaded = loadTunings(device(), dir / "t.json");
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_TRUE(loaded->has_value());
    const Tunings& l = **loaded;
    ASSERT_EQ(l.entries.size(), 2u);
    const std::optional<ops::Conv2dTiling> c = l.conv2d(convConfig(), 2, 1);
    ASSERT_TRUE(c);
    EXPECT_EQ(describe(*c), describe(conv));
    EXPECT_EQ(c->workgroupSize, 32u);
    EXPECT_FALSE(c->texelInput);
    const std::optional<ops::FullyConnectedTiling> f = l.fullyConnected(fcConfig());
    ASSERT_TRUE(f);
    EXPECT_EQ(describe(*f), describe(fc));
    EXPECT_EQ(f->batchTile, 2u);
    EXPECT_DOUBLE_EQ(l.entries.at(tuningKey({"fc", fcConfig(), 1, 1})).ruleMicroseconds, 4.0);
    // Other shapes (or another dispatch of the same shapes) have none.
    EXPECT_FALSE(l.conv2d(convConfig(), 1, 1));
    ops::FullyConnectedConfig other = fcConfig();
    other.outFeatures = 38;
    EXPECT_FALSE(l.fullyConnected(other));
    // No file: no tunings, no error.
    auto none = loadTunings(device(), dir / "absent.json");
    ASSERT_TRUE(none);
    EXPECT_FALSE(none->has_value());
}

TEST_F(TuningTest, DamagedTuningsAreAClearErrorAndOtherKernelsTuningsAreNotUsed) {
    testing::TempDir dir;
    Tunings t;
    t.entries[tuningKey({"fc", fcConfig(), 1, 1})] = {ops::FullyConnectedTiling{}, 1.0, 2.0};
    ASSERT_TRUE(saveTunings(device(), t, dir / "t.json"));
    std::string text;
    {
        std::ifstream in(dir / "t.json");
        text.assign(std::istreambuf_iterator<char>(in), {});
    }
    { // truncated, as a full disk or a crash mid-write would leave it
        std::ofstream out(dir / "cut.json");
        out << text.substr(0, text.size() / 2);
    }
    auto cut = loadTunings(device(), dir / "cut.json");
    ASSERT_FALSE(cut);
    EXPECT_NE(cut.error().message.find((dir / "cut.json").string()), std::string::npos) << cut.error().message;
    EXPECT_NE(cut.error().message.find("vkface bench --tune"), std::string::npos) << cut.error().message;

    nlohmann::json j = nlohmann::json::parse(text);
    j["layers"][0]["tiling"].erase("kSteps");
    {
        std::ofstream out(dir / "missing.json");
        out << j.dump();
    }
    auto missing = loadTunings(device(), dir / "missing.json");
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("kSteps"), std::string::npos) << missing.error().message;

    j = nlohmann::json::parse(text);
    j["kernels"] = "0000000000000000";
    {
        std::ofstream out(dir / "stale.json");
        out << j.dump();
    }
    auto stale = loadTunings(device(), dir / "stale.json");
    ASSERT_TRUE(stale) << stale.error().message;
    EXPECT_FALSE(stale->has_value()) << "tilings measured with other kernels were used";

    // A save that cannot write leaves the old file as it was.
    const std::filesystem::path blocked = dir / "blocked.json";
    std::filesystem::create_directories(temporaryFileFor(blocked)); // the temporary file's name is taken
    EXPECT_FALSE(saveTunings(device(), t, blocked));
    EXPECT_FALSE(std::filesystem::exists(blocked));
}

TEST_F(TuningTest, TuningKeepsATilingCheckedAgainstTheRulesAndNoSlower) {
    TuningOptions options;
    options.runs = 3;
    options.passes = 1;
    std::vector<std::string> lines;
    options.progress = [&](const std::string& line) { lines.push_back(line); };
    for (const TunableLayer& layer : {TunableLayer{"conv", convConfig(), 2, 1}, TunableLayer{"fc", fcConfig(), 1, 1}}) {
        SCOPED_TRACE(layer.name);
        lines.clear();
        auto t = tuneLayer(device(), layer, options);
        ASSERT_TRUE(t) << t.error().message;
        EXPECT_EQ(t->key, tuningKey(layer));
        EXPECT_GT(t->candidates, 5u);
        EXPECT_EQ(t->rejected, 0u) << "a tiling computed other outputs than the rule's";
        // A line per tiling timed, and one for the rounds that confirm a winner other than the rule.
        const auto confirmations = std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
            return l.find("alternated rounds") != std::string::npos;
        });
        EXPECT_LE(confirmations, 1);
        EXPECT_EQ(lines.size() - confirmations, t->candidates);
        if (t->tunedTiling != t->ruleTiling) {
            EXPECT_EQ(confirmations, 1);
        }
        EXPECT_GT(t->entry.ruleMicroseconds, 0.0);
        EXPECT_LE(t->entry.microseconds, t->entry.ruleMicroseconds);
        EXPECT_EQ(lines.front().rfind(layer.name + ": rule " + t->ruleTiling, 0), 0u) << lines.front();
    }
    TunableLayer empty{"fc", fcConfig(), 1, 1};
    std::get<ops::FullyConnectedConfig>(empty.config).inFeatures = 0;
    EXPECT_FALSE(tuneLayer(device(), empty, options));
    options.runs = 0;
    EXPECT_FALSE(tuneLayer(device(), {"fc", fcConfig(), 1, 1}, options));
}

// Two tuned layers checked in place against a workload whose rows say the first's tiling wins and the
// second's loses (the key of the second serves two layers, whose rows are summed).
TEST(TuningInPlace, KeepsOnlyTilingsThatWinInsideTheWorkload) {
    ops::FullyConnectedConfig other = fcConfig();
    other.outFeatures = 50;
    const std::vector<TunableLayer> layers{
        {"mouth: fc", fcConfig(), 1, 1}, {"mouth: fc3", other, 1, 1}, {"eye: fc3", other, 1, 1}};
    ops::FullyConnectedTiling rule, faster, slower;
    faster.kSteps = 8, slower.kSteps = 4;
    auto result = [&](const TunableLayer& layer, const ops::FullyConnectedTiling& best) {
        LayerTuning t;
        t.name = layer.name, t.key = tuningKey(layer);
        t.entry = {best, 1.0, 2.0};
        t.rule = rule;
        t.ruleTiling = describe(rule), t.tunedTiling = describe(best);
        return t;
    };
    std::vector<LayerTuning> results{result(layers[0], faster), result(layers[1], slower)};
    std::uint32_t calls = 0;
    const TimeWorkload time = [&](bool tuned) -> Result<LayerTimes> {
        ++calls;
        // The first layer: 80 us tuned against 100 (two-pass: its sum dispatch counts too); the second's two
        // layers: 30 + 30 tuned against 25 + 25.
        return LayerTimes{{"mouth: fc", tuned ? 70.0 : 90.0},
                          {"mouth: fc (sum)", 10.0},
                          {"mouth: fc3", tuned ? 30.0 : 25.0},
                          {"eye: fc3", tuned ? 30.0 : 25.0},
                          {std::string(kBarrier), 40.0}};
    };
    auto checks = confirmInPlace(results, layers, time, {});
    ASSERT_TRUE(checks) << checks.error().message;
    ASSERT_EQ(checks->size(), 2u);
    EXPECT_EQ(calls, 2 * (*checks)[0].rounds);
    EXPECT_TRUE((*checks)[0].kept);
    EXPECT_DOUBLE_EQ((*checks)[0].tunedUs, 80.0);
    EXPECT_DOUBLE_EQ((*checks)[0].ruleUs, 100.0);
    EXPECT_EQ((*checks)[0].wins, (*checks)[0].rounds);
    EXPECT_EQ((*checks)[1].name, "mouth: fc3 (+1 of the same shapes)");
    EXPECT_FALSE((*checks)[1].kept);
    EXPECT_DOUBLE_EQ((*checks)[1].tunedUs, 60.0);
    EXPECT_EQ((*checks)[1].wins, 0u);
    EXPECT_EQ(std::get<ops::FullyConnectedTiling>(results[0].entry.tiling).kSteps, 8u);
    EXPECT_DOUBLE_EQ(results[0].entry.microseconds, 80.0);
    // The loser goes back to the rule's tiling.
    EXPECT_EQ(std::get<ops::FullyConnectedTiling>(results[1].entry.tiling).kSteps, rule.kSteps);
    EXPECT_EQ(results[1].tunedTiling, results[1].ruleTiling);

    // A layer the workload's rows do not name cannot be judged.
    std::vector<LayerTuning> unnamed{result(layers[0], faster)};
    auto missing = confirmInPlace(unnamed, layers, [](bool) -> Result<LayerTimes> { return LayerTimes{}; }, {});
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("mouth: fc"), std::string::npos) << missing.error().message;
}

// The entries (dispatches and barriers) one run of the network records.
std::vector<std::string> profiledEntries(DeviceContext& device, const Network& net) {
    auto profiler = Profiler::create(device, 16, 1);
    EXPECT_TRUE(profiler);
    auto commands = RecordedCommands::create(device, "tuned network");
    EXPECT_TRUE(commands);
    EXPECT_TRUE(commands->record(
        0, [&](Recorder& r) { return net.record(r); }, profiler->get(), 0));
    EXPECT_TRUE(commands->submitAndWait(0));
    EXPECT_TRUE((*profiler)->collect(0));
    std::vector<std::string> labels;
    for (const KernelStats& s : (*profiler)->stats(0)) {
        labels.push_back(s.info.label);
    }
    return labels;
}

TEST_F(TuningTest, ANetworkRunsItsLayersWithTheTilingsTunedForThem) {
    auto plain = Network::create(device(), smallNet(), {});
    ASSERT_TRUE(plain) << plain.error().message;
    EXPECT_EQ((*plain)->tunedLayerCount(), 0u);
    const std::vector<TunableLayer> layers = (*plain)->tunableLayers();
    ASSERT_EQ(layers.size(), 2u);
    EXPECT_EQ(layers[0].name, "conv");
    EXPECT_EQ(layers[1].name, "fc");
    EXPECT_EQ(profiledEntries(device(), **plain), (std::vector<std::string>{"conv", std::string(kBarrier), "fc"}));

    // Tilings the rules would not pick: narrow convolution blocks, and the fully connected layer's partial
    // sums added up by a second dispatch.
    ops::Conv2dTiling conv;
    conv.outputsPerRow = 2, conv.channelVec4s = 1, conv.unrollRows = true;
    ops::FullyConnectedTiling fc;
    fc.kSteps = 8, fc.words = 1, fc.fusedSum = false;
    Tunings t;
    t.entries[tuningKey(layers[0])] = {conv, 1, 2};
    t.entries[tuningKey(layers[1])] = {fc, 1, 2};
    NetworkOptions options;
    options.tunings = &t;
    auto tuned = Network::create(device(), smallNet(), options);
    ASSERT_TRUE(tuned) << tuned.error().message;
    EXPECT_EQ((*tuned)->tunedLayerCount(), 2u);
    EXPECT_EQ((*tuned)->options().tunings, nullptr);
    EXPECT_EQ(profiledEntries(device(), **tuned),
              (std::vector<std::string>{"conv", std::string(kBarrier), "fc", std::string(kBarrier), "fc (sum)"}));

    const std::vector<float> x = testing::randomUniform(3 * 21 * 23, -1.0f, 1.0f, 7);
    ASSERT_TRUE((*tuned)->setInput("x", x));
    ASSERT_TRUE((*tuned)->run());
    auto y = (*tuned)->readOutput("y");
    ASSERT_TRUE(y);
    const auto ref = testing::runGraphReference((*tuned)->graph(), 1, {{"x", x}});
    EXPECT_MATCHES_REFERENCE(*y, ref.at("y"), 1e-5);
}

} // namespace
} // namespace vkface
