// Output shaping: the One Euro filter against its definition, and the range remap with its file errors.
#include "stream/one_euro.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

namespace vkface::stream {
namespace {

constexpr double kRate = 60.0; // samples per second, the eye camera's rate

double deviation(const std::vector<double>& v) {
    double mean = 0, sq = 0;
    for (double x : v) {
        mean += x;
    }
    mean /= double(v.size());
    for (double x : v) {
        sq += (x - mean) * (x - mean);
    }
    return std::sqrt(sq / double(v.size()));
}

TEST(OneEuro, AConstantInputConverges) {
    OneEuroFilter f({.minCutoff = 1.0, .beta = 0.5, .dCutoff = 1.0});
    EXPECT_EQ(f.filter(0.0, 0.0), 0.0); // the first sample passes through
    double y = 0;
    for (int n = 1; n <= 5 * int(kRate); ++n) {
        const double before = y;
        y = f.filter(0.8, n / kRate);
        ASSERT_GE(y, before); // monotone: no overshoot
        ASSERT_LE(y, 0.8);
    }
    EXPECT_NEAR(y, 0.8, 1e-4);
    EXPECT_EQ(f.filter(0.8, 6.0), f.filter(0.8, 6.0 + 1.0 / kRate)) << "a settled filter stays put";
}

TEST(OneEuro, JitterIsReduced) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> noise(-0.05, 0.05);
    OneEuroFilter f({.minCutoff = 1.0, .beta = 0.5, .dCutoff = 1.0});
    std::vector<double> in, out;
    for (int n = 0; n < 10 * int(kRate); ++n) {
        const double x = 0.5 + noise(rng);
        const double y = f.filter(x, n / kRate);
        if (n >= int(kRate)) { // past the start
            in.push_back(x);
            out.push_back(y);
        }
    }
    EXPECT_LT(deviation(out), 0.25 * deviation(in)) << deviation(out) << " against " << deviation(in);
}

TEST(OneEuro, FollowsAStepWithTheLowPassLag) {
    // beta = 0: a plain first-order low-pass, y_n = 1 - (1 - a)^n with a = 1 / (1 + tau / dt).
    const double cutoff = 2.0, dt = 1.0 / kRate;
    const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff), a = 1.0 / (1.0 + tau / dt);
    OneEuroFilter plain({.minCutoff = cutoff, .beta = 0.0, .dCutoff = 1.0});
    plain.filter(0.0, 0.0);
    int plainHalf = 0;
    for (int n = 1; n <= 60; ++n) {
        const double y = plain.filter(1.0, n * dt);
        EXPECT_NEAR(y, 1.0 - std::pow(1.0 - a, n), 1e-12) << n;
        if (plainHalf == 0 && y >= 0.5) {
            plainHalf = n;
        }
    }
    // Halfway after ln 2 / -ln(1 - a) samples: 4 at 60 Hz (67 ms) for a 2 Hz cutoff.
    EXPECT_EQ(plainHalf, int(std::ceil(std::log(0.5) / std::log(1.0 - a))));
    EXPECT_EQ(plainHalf, 4);

    // With beta the cutoff rises with the speed: the same step is followed sooner.
    OneEuroFilter adaptive({.minCutoff = cutoff, .beta = 1.0, .dCutoff = 1.0});
    adaptive.filter(0.0, 0.0);
    int adaptiveHalf = 0;
    for (int n = 1; n <= 60 && adaptiveHalf == 0; ++n) {
        adaptiveHalf = adaptive.filter(1.0, n * dt) >= 0.5 ? n : 0;
    }
    EXPECT_GT(adaptiveHalf, 0);
    EXPECT_LT(adaptiveHalf, plainHalf);
}

TEST(OneEuro, RepeatedOrOldTimesChangeNothing) {
    OneEuroFilter f;
    f.filter(0.0, 1.0);
    const double y = f.filter(1.0, 1.1);
    EXPECT_EQ(f.filter(0.3, 1.1), y);
    EXPECT_EQ(f.filter(0.3, 0.5), y);
    EXPECT_EQ(f.filter(std::nan(""), 1.2), y);
    f.reset();
    EXPECT_EQ(f.filter(0.3, 0.0), 0.3);
}

TEST(OneEuro, BadParametersAreRefused) {
    EXPECT_TRUE(checkOneEuroParams({}).ok());
    EXPECT_FALSE(checkOneEuroParams({.minCutoff = 0.0}).ok());
    EXPECT_FALSE(checkOneEuroParams({.beta = -1.0}).ok());
    EXPECT_FALSE(checkOneEuroParams({.dCutoff = std::nan("")}).ok());
    auto shaper = OutputShaper::create({.smoothing = OneEuroParams{.minCutoff = -2.0}});
    ASSERT_FALSE(shaper.ok());
    EXPECT_NE(shaper.error().message.find("min cutoff"), std::string::npos);
}

TEST(RangeRemap, MapsTheRangeToZeroOneAndClamps) {
    auto r = RangeRemap::parse(R"({"jawOpen": [0.2, 0.6], "mouthSmileLeft": [-1, 3]})", "remap.json");
    ASSERT_TRUE(r.ok()) << r.error().message;
    const std::size_t jaw = rig::indexOf("jawOpen").value();
    EXPECT_EQ(r->apply(jaw, 0.1f), 0.0f);
    EXPECT_NEAR(r->apply(jaw, 0.4f), 0.5f, 1e-6);
    EXPECT_EQ(r->apply(jaw, 0.9f), 1.0f);
    EXPECT_EQ(r->apply(jaw, std::nanf("")), 0.0f);
    const std::size_t smile = rig::indexOf("mouthSmileLeft").value();
    EXPECT_NEAR(r->apply(smile, 1.0f), 0.5f, 1e-6);
    const std::size_t pucker = rig::indexOf("mouthPucker").value();
    EXPECT_EQ(r->apply(pucker, 0.37f), 0.37f); // not listed: unchanged
    EXPECT_FALSE(r->range(pucker).has_value());
}

TEST(RangeRemap, FileErrorsNameTheFileAndTheField) {
    auto error = [](std::string_view json) {
        auto r = RangeRemap::parse(json, "remap.json");
        EXPECT_FALSE(r.ok()) << json;
        return r.ok() ? std::string() : r.error().message;
    };
    EXPECT_NE(error("{\"jawOpen\": [0, 1]").find("remap.json: not valid JSON"), std::string::npos);
    EXPECT_NE(error("[0, 1]").find("remap.json: expected a JSON object"), std::string::npos);
    EXPECT_NE(error(R"({"jaw": [0, 1]})").find("remap.json: \"jaw\" is not a rig shape"), std::string::npos);
    EXPECT_NE(error(R"({"jawOpen": [0.8, 0.1]})").find("remap.json: \"jawOpen\": in_min must be below in_max"),
              std::string::npos);
    EXPECT_NE(error(R"({"jawOpen": [0.5, 0.5]})").find("in_min must be below in_max"), std::string::npos);
    EXPECT_NE(error(R"({"jawOpen": [1]})").find("remap.json: \"jawOpen\": expected [in_min, in_max]"),
              std::string::npos);
    EXPECT_NE(error(R"({"jawOpen": "0-1"})").find("\"jawOpen\": expected [in_min, in_max]"), std::string::npos);
    EXPECT_NE(error(R"({"jawOpen": [0, "1"]})").find("\"jawOpen\": expected"), std::string::npos);
    auto missing = RangeRemap::load("/nonexistent/remap.json");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("/nonexistent/remap.json"), std::string::npos);
}

TEST(OutputShaper, RemapsThenSmooths) {
    testing::TempDir dir;
    const std::filesystem::path file = dir / "remap.json";
    std::ofstream(file) << R"({"jawOpen": [0.0, 0.5]})";
    auto shaper = OutputShaper::create({.smoothing = OneEuroParams{}, .remapFile = file.string()});
    ASSERT_TRUE(shaper.ok()) << shaper.error().message;
    EXPECT_TRUE(shaper->active());
    const std::size_t jaw = rig::indexOf("jawOpen").value();
    std::array<float, rig::kShapeCount> w{};
    w[jaw] = 0.25f;
    shaper->apply(w, 0.0);
    EXPECT_NEAR(w[jaw], 0.5f, 1e-6); // remapped; the first sample passes the filter
    w[jaw] = 1.0f;                   // remapped to 1 (clamped), then smoothed
    shaper->apply(w, 1.0 / kRate);
    EXPECT_GT(w[jaw], 0.5f);
    EXPECT_LT(w[jaw], 1.0f);

    OutputShaper none;
    EXPECT_FALSE(none.active());
    std::array<float, rig::kShapeCount> v{};
    v[jaw] = 0.3f;
    none.apply(v, 0.0);
    EXPECT_EQ(v[jaw], 0.3f);
    auto missing = OutputShaper::create({.remapFile = (dir / "none.json").string()});
    EXPECT_FALSE(missing.ok());
}

} // namespace
} // namespace vkface::stream
