#include "train/figures.hpp"

#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace vkface::train {
namespace {

namespace fs = std::filesystem;
using synth::Camera;
using synth::Split;

// Two clusters of `each` points in `dims` dimensions, centres 0 and 4, a little noise; cluster 0 first.
std::vector<float> twoClusters(std::size_t each, std::size_t dims) {
    std::vector<float> points;
    std::uint32_t state = 7;
    auto noise = [&] {
        state = state * 1664525u + 1013904223u;
        return (static_cast<float>(state >> 8) / 16777216.0f - 0.5f) * 0.6f;
    };
    for (std::size_t i = 0; i < 2 * each; ++i) {
        for (std::size_t k = 0; k < dims; ++k) {
            points.push_back((i < each ? 0.0f : 4.0f) + noise());
        }
    }
    return points;
}

TEST(Embedding, TsneKeepsClustersApartAndIsDeterministic) {
    const std::size_t each = 25, dims = 8;
    const std::vector<float> points = twoClusters(each, dims);
    TsneOptions o;
    o.iterations = 500;
    o.perplexity = 10;
    const std::vector<float> y = tsne(points, dims, o);
    ASSERT_EQ(y.size(), 4 * each);
    for (std::size_t i = 0; i < 2 * each; ++i) {
        std::size_t nearest = i;
        double best = INFINITY;
        for (std::size_t j = 0; j < 2 * each; ++j) {
            const double d = std::hypot(y[2 * i] - y[2 * j], y[2 * i + 1] - y[2 * j + 1]);
            if (j != i && d < best) {
                best = d;
                nearest = j;
            }
        }
        EXPECT_EQ(i < each, nearest < each) << "point " << i << "'s nearest neighbour is in the other cluster";
    }
    EXPECT_EQ(tsne(points, dims, o), y);
}

TEST(Embedding, PcaFindsTheLineThePointsLieOn) {
    // Points along (1, 2, 0, -1) with a small offset off it: the first component orders them, the second is small.
    std::vector<float> points;
    for (int i = 0; i < 9; ++i) {
        const float t = static_cast<float>(i);
        points.insert(points.end(), {t, 2 * t, 0.01f * static_cast<float>(i % 2), -t});
    }
    const std::vector<float> y = pca(points, 4);
    ASSERT_EQ(y.size(), 18u);
    const float sign = y[2 * 8] > y[0] ? 1.0f : -1.0f;
    for (int i = 1; i < 9; ++i) {
        EXPECT_NEAR(sign * (y[2 * i] - y[2 * (i - 1)]), std::sqrt(6.0f), 1e-3f) << i;
        EXPECT_LT(std::abs(y[2 * i + 1]), 0.02f) << i;
    }
}

class FiguresTest : public vkface::testing::DeviceTest {
protected:
    void SetUp() override {
        synth::Take take = synth::testing::testTake(9, Split::HeldOut, 0.4);
        take.about = {{"segments",
                       {{{"kind", "sentence"}, {"label", "a"}, {"start", 0.0}, {"end", 0.21}},
                        {{"kind", "expression"}, {"label", "smile"}, {"start", 0.21}, {"end", 10.0}}}}};
        ASSERT_TRUE(synth::testing::writeTestDataset(device(), dir_ / "set",
                                                     {synth::testing::testTake(8, Split::HeldOut, 0.2), take}));
        dataset_ = std::move(*synth::Dataset::open(dir_ / "set"));
        // Predictions by hand: jawOpen descending with the frame, every other output 0.5.
        CameraPredictions& p = evaluation_.mouthFrames;
        p.outputs = 50;
        for (std::uint64_t f = 0; f < dataset_->frames(Camera::Mouth); ++f) {
            p.frames.push_back(f);
            for (std::uint32_t s = 0; s < 50; ++s) {
                p.expression.push_back(s == 0 ? 1.0f - 0.01f * static_cast<float>(f) : 0.5f);
            }
        }
    }
    vkface::testing::TempDir dir_{"vkface-figures"};
    std::optional<synth::Dataset> dataset_;
    Evaluation evaluation_;
};

TEST_F(FiguresTest, TheStripShowsFramesAtEvenlySpacedRanks) {
    ASSERT_EQ(rig::shapes()[0].name, "jawOpen");
    const Result<StripFigure> s = writeSortedStrip(dir_ / "strip.png", *dataset_, evaluation_, "jawOpen", 3);
    ASSERT_TRUE(s) << s.error().message;
    const std::uint64_t last = dataset_->frames(Camera::Mouth) - 1;
    EXPECT_EQ(s->frames, (std::vector<std::uint64_t>{last, last - last / 2, 0})); // lowest predicted first
    for (std::size_t j = 0; j < 3; ++j) {
        EXPECT_FLOAT_EQ(s->predicted[j], 1.0f - 0.01f * static_cast<float>(s->frames[j]));
        EXPECT_EQ(s->truth[j], dataset_->labels(Camera::Mouth).rigWeights(s->frames[j])[0]);
    }
    const Result<renderer::Image> png = renderer::readPng(dir_ / "strip.png", 3);
    ASSERT_TRUE(png) << png.error().message;
    EXPECT_EQ(png->width, 3u * (160 + 4) + 4); // the 80x60 field at twice its size, with gaps
    EXPECT_EQ(png->height, 24u + 120 + 36);

    const Result<StripFigure> unknown = writeSortedStrip(dir_ / "x.png", *dataset_, evaluation_, "jawWobble");
    ASSERT_FALSE(unknown);
    EXPECT_NE(unknown.error().message.find("jawWobble"), std::string::npos);
    const Result<StripFigure> eye = writeSortedStrip(dir_ / "x.png", *dataset_, evaluation_, "eyeBlinkLeft");
    ASSERT_FALSE(eye);
    EXPECT_NE(eye.error().message.find("no eye network"), std::string::npos) << eye.error().message;
    EXPECT_FALSE(fs::exists(dir_ / "x.png"));
}

TEST_F(FiguresTest, FramesAreColouredByTheirSegmentOrTheirLabel) {
    std::map<std::string, std::size_t> seen;
    for (std::uint64_t f = 0; f < dataset_->frames(Camera::Mouth); ++f) {
        const std::string activity = frameActivity(*dataset_, Camera::Mouth, f);
        const synth::Sequence& s = dataset_->sequenceOf(Camera::Mouth, f);
        const double t = dataset_->labels(Camera::Mouth).times[f] - s.start;
        if (s.about.contains("segments")) {
            EXPECT_EQ(activity, t < 0.21 ? "sentence" : "expression") << f;
        } else {
            EXPECT_EQ(activity, dataset_->labels(Camera::Mouth).neutral[f] >= 0.5f ? "neutral" : "expressive") << f;
        }
        ++seen[activity];
    }
    EXPECT_EQ(seen.size(), 4u);

    EmbeddingOptions o;
    o.tsneOptions.iterations = 200;
    const Result<EmbeddingFigure> e = writeEmbedding(dir_ / "embedding.png", *dataset_, evaluation_, o);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_EQ(e->method, "t-SNE");
    EXPECT_EQ(e->points, evaluation_.mouthFrames.frames.size());
    EXPECT_EQ(e->activities, seen);
    const Result<renderer::Image> png = renderer::readPng(dir_ / "embedding.png", 3);
    ASSERT_TRUE(png) << png.error().message;
    EXPECT_EQ(png->width, 640u);
}

} // namespace
} // namespace vkface::train
