#include "engine/network.hpp"
#include "engine/profile_report.hpp"
#include "engine/recorded_commands.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_builder.hpp"
#include "tests/support/temp_dir.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

namespace vkface {
namespace {

using Ints = std::vector<std::int64_t>;

graph::Graph smallNet() {
    testing::GraphBuilder b;
    b.input("x", {1, 3, 33, 35});
    b.node("Conv", "conv", {"x", b.weights("w", {5, 3, 3, 3}, 0.3f)}, {"c"}, {{"kernel_shape", Ints{3, 3}}});
    b.node("Relu", "relu", {"c"}, {"r"});
    b.node("MaxPool", "pool", {"r"}, {"p"}, {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
    b.node("Flatten", "flatten", {"p"}, {"f"});
    // 1200 input features: more than one subgroup covers, so the layer leaves partial sums (which its last
    // workgroups add up in the same dispatch).
    b.node("Gemm", "fc", {"f", b.weights("fw", {7, 5 * 15 * 16}, 0.1f)}, {"y"}, {{"transB", std::int64_t(1)}});
    b.output("y");
    return b.build();
}

class ProfilerTest : public testing::DeviceTest {};

TEST_F(ProfilerTest, TimesEveryKernelUnderItsNodeName) {
    auto net = Network::create(device(), smallNet(), {});
    ASSERT_TRUE(net) << net.error().message;
    auto profiler = Profiler::create(device(), 64, 2);
    ASSERT_TRUE(profiler) << profiler.error().message;
    auto commands = RecordedCommands::create(device(), "profiled");
    ASSERT_TRUE(commands);
    ASSERT_TRUE(commands->record(
        0, [&](Recorder& r) { return (*net)->record(r); }, profiler->get(), 1));
    for (int run = 0; run < 3; ++run) {
        ASSERT_TRUE(commands->submitAndWait(0));
        auto ready = (*profiler)->collect(1);
        ASSERT_TRUE(ready);
        EXPECT_TRUE(*ready);
    }
    const std::vector<KernelStats> stats = (*profiler)->stats(1);
    // conv (with the ReLU and the pool fused), the barrier between them (timed on its own), and fc (split over
    // the input features, with its sum fused). The barrier the network records before its first dispatch is
    // not timed.
    ASSERT_EQ(stats.size(), 3u);
    EXPECT_EQ(stats[0].info.label, "conv");
    EXPECT_EQ(stats[0].info.kernel, "conv2d+maxpool");
    EXPECT_EQ(stats[1].info.label, kBarrier);
    EXPECT_EQ(stats[1].info.kernel, kBarrier);
    EXPECT_EQ(stats[1].info.flops + stats[1].info.bytes, 0u);
    EXPECT_EQ(stats[2].info.label, "fc");
    for (const KernelStats& s : stats) {
        EXPECT_EQ(s.samples, 3u);
        EXPECT_GE(s.medianNs, 0.0);
        EXPECT_LE(s.minNs, s.medianNs);
        EXPECT_GE(s.maxNs, s.medianNs);
        if (s.info.kernel != kBarrier) {
            EXPECT_GT(s.medianNs, 0.0);
            EXPECT_GT(s.info.bytes, 0u);
        }
    }
    const std::string table = kernelTable(kernelRows(stats, Roofline{}));
    EXPECT_NE(table.find("barrier"), std::string::npos) << table;
    EXPECT_EQ(stats[0].info.flops, 2ull * 5 * 30 * 32 * 3 * 3 * 3) << "the convolution's outputs the pool reads";
    EXPECT_TRUE((*profiler)->samples(0).empty()) << "slot 0 was not used";
}

TEST_F(ProfilerTest, TraceIsChromeTraceEventJson) {
    Roofline roofline;
    roofline.fp32Gflops = 100, roofline.readGBps = 10;
    KernelStats a;
    a.info = {"frame_t.large.conv1", "conv2d", "1x3x58x65 -> 1x32x53x60", 44'000'000, 1'000'000};
    a.medianNs = a.minNs = a.maxNs = 1e6;
    KernelStats b;
    b.info = {"fc1", "fully_connected_f16", "1x37632x1x1 -> 1x1000x1x1", 75'264'000, 75'300'000};
    b.medianNs = b.minNs = b.maxNs = 1e7;
    const auto rows = kernelRows({a, b}, roofline);
    EXPECT_NEAR(rows[0].gflops, 44.0, 1e-9);
    EXPECT_NEAR(rows[0].roofline, 0.44, 1e-9) << "compute-bound: judged against the multiply-add peak";
    EXPECT_NEAR(rows[1].gbps, 7.53, 1e-9);
    EXPECT_NEAR(rows[1].roofline, 0.753, 1e-9) << "memory-bound: judged against the read bandwidth";
    EXPECT_EQ(rows[0].bound, "compute");
    EXPECT_EQ(rows[1].bound, "memory");

    const std::string text = chromeTrace(rows, {{{{0, 1e6}, {1.5e6, 11.5e6}}}, {{{0, 1e6}, {1e6, 11e6}}}}, "test");
    const nlohmann::json trace = nlohmann::json::parse(text);
    ASSERT_TRUE(trace.contains("traceEvents"));
    ASSERT_TRUE(trace["traceEvents"].is_array());
    std::set<std::string> names;
    double lastEnd = -1;
    int complete = 0;
    for (const auto& e : trace["traceEvents"]) {
        ASSERT_TRUE(e.contains("ph") && e["ph"].is_string());
        ASSERT_TRUE(e.contains("pid") && e["pid"].is_number_integer());
        ASSERT_TRUE(e.contains("name") && e["name"].is_string());
        if (e["ph"] == "X") {
            ++complete;
            ASSERT_TRUE(e["ts"].is_number() && e["dur"].is_number() && e["tid"].is_number_integer());
            EXPECT_GE(e["dur"].get<double>(), 0.0);
            EXPECT_GE(e["ts"].get<double>(), lastEnd) << "runs follow one another on the track";
            lastEnd = e["ts"].get<double>() + e["dur"].get<double>();
            names.insert(e["name"].get<std::string>());
            EXPECT_TRUE(e["args"].contains("shapes"));
            EXPECT_TRUE(e["args"]["bound"].is_string());
        } else {
            EXPECT_EQ(e["ph"], "M");
        }
    }
    EXPECT_EQ(complete, 4);
    EXPECT_EQ(names, (std::set<std::string>{"frame_t.large.conv1", "fc1"}));
    EXPECT_NEAR(trace["traceEvents"][3]["dur"].get<double>(), 10000.0, 1e-6) << "microseconds";
}

// A kernel under twice the device's dispatch floor is marked launch-bound, whichever side of the ridge it is on;
// with no floor measured, none is.
TEST_F(ProfilerTest, KernelsNearTheDispatchFloorAreLaunchBound) {
    Roofline roofline;
    roofline.fp32Gflops = 100, roofline.readGBps = 10, roofline.dispatchUs = 30;
    KernelStats small;
    small.info = {"fc3", "fully_connected (int8)", "1x1000x1x1 -> 1x50x1x1", 100'000, 50'000};
    small.medianNs = small.minNs = small.maxNs = 59'000;
    KernelStats large = small;
    large.info.label = "fc2";
    large.medianNs = large.minNs = large.maxNs = 61'000;
    auto rows = kernelRows({small, large}, roofline);
    EXPECT_EQ(rows[0].bound, "launch");
    EXPECT_EQ(rows[1].bound, "memory");
    const std::string table = kernelTable(rows);
    EXPECT_NE(table.find("launch"), std::string::npos) << table;
    roofline.dispatchUs = 0;
    EXPECT_EQ(kernelRows({small}, roofline)[0].bound, "memory");
}

TEST_F(ProfilerTest, RooflineMicrokernelsCheckTheirResults) {
    auto r = measureRoofline(device(), 1);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GT(r->fp32Gflops, 0.0);
    EXPECT_GT(r->readGBps, 0.0);
    EXPECT_GT(r->dispatchUs, 0.0);
    EXPECT_EQ(r->fp16Gflops > 0.0, device().features().fp16Arithmetic);
    const std::string table = kernelTable(kernelRows({}, *r));
    EXPECT_NE(table.find("kernel"), std::string::npos);
}

// The cache: figures written before the dispatch floor was measured are kept and gain it; a damaged file is
// measured again and replaced; a complete one is read as it is.
TEST_F(ProfilerTest, RooflineCacheKeepsItsFiguresAndGainsTheDispatchFloor) {
    testing::TempDir dir("vkface-roofline");
    const auto file = dir / "roofline.json";
    {
        std::ofstream out(file);
        out << R"({"device": "test", "fp32_gflops": 123.5, "fp16_gflops": 0, "storage_read_gbps": 4.5,
                   "texel_read_gbps": 17.25})";
    }
    auto r = deviceRoofline(device(), file, false);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(r->fromCache);
    EXPECT_EQ(r->fp32Gflops, 123.5);
    EXPECT_EQ(r->readGBps, 17.25);
    EXPECT_GT(r->dispatchUs, 0.0);
    nlohmann::json saved = nlohmann::json::parse(std::ifstream(file));
    EXPECT_EQ(saved.at("fp32_gflops").get<double>(), 123.5);
    EXPECT_EQ(saved.at("dispatch_us").get<double>(), r->dispatchUs);

    saved["dispatch_us"] = 12.0;
    std::ofstream(file) << saved.dump();
    auto again = deviceRoofline(device(), file, false);
    ASSERT_TRUE(again) << again.error().message;
    EXPECT_EQ(again->dispatchUs, 12.0) << "a complete cache is read, not measured";

    std::ofstream(file) << R"({"fp32_gflops": 1)";
    auto damaged = deviceRoofline(device(), file, false);
    ASSERT_TRUE(damaged) << damaged.error().message;
    EXPECT_FALSE(damaged->fromCache);
    EXPECT_GT(damaged->readGBps, 0.0);
    EXPECT_NO_THROW((void)nlohmann::json::parse(std::ifstream(file)).at("dispatch_us").get<double>());
}

} // namespace
} // namespace vkface
