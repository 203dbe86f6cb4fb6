// The models shipped in models/ cannot silently rot: a held-out synthetic subject (a seed training never used)
// is rendered here, in the test, performing a sentence and a few expressions, and the shipped networks are
// evaluated on it. The test fails when an error rises above the figure models/accuracy.json publishes for this
// clip by more than the margin stated there, or the neutral accuracy or the share of the weights' variance the
// expression networks explain falls below it by more than its margin; and whenever an expression network no
// longer explains any of it (no better than a constant answer).
#include "train/evaluation.hpp"

#include "align/speech_corpus.hpp"
#include "synth/headset.hpp"
#include "synth/take.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace vkface::train {
namespace {

namespace fs = std::filesystem;

const fs::path kModels = "models";

// The clip: held-out subject `identityIndex` of the held-out seeds (not one of those models/README.md's held-out
// set holds), speaking one sentence and holding a smile, the tongue out, a pucker and a jaw drop (with brows up
// overlaid), neutral stretches between: about 13 s, 400 mouth and 800 eye frames.
Result<void> renderClip(DeviceContext& device, const fs::path& folder, std::uint32_t identityIndex) {
    const synth::Identity identity = synth::Identity::random(synth::identitySeed(synth::Split::HeldOut, identityIndex));
    VKFACE_ASSIGN(const std::vector<std::string> sentences, align::readLines("../shared/data/harvard-sentences.txt"));
    synth::Script script;
    using synth::SegmentKind;
    script.items = {{.kind = SegmentKind::Sentence, .text = sentences.at(0)},
                    {.kind = SegmentKind::Expression, .text = "smile", .seconds = 1.0},
                    {.kind = SegmentKind::Expression, .text = "tongueOut", .seconds = 1.0},
                    {.kind = SegmentKind::Expression, .text = "pucker", .seconds = 1.0},
                    {.kind = SegmentKind::Expression, .text = "jawDrop", .seconds = 1.0, .overlay = "browsUp"}};
    VKFACE_ASSIGN(const synth::Performance performance, synth::perform(identity, script));
    const synth::SessionConditions conditions = identity.conditions(0);
    synth::DatasetOptions options;
    options.description = {{"test", "shipped models' regression clip"}};
    VKFACE_ASSIGN(std::unique_ptr<synth::DatasetWriter> writer, synth::DatasetWriter::create(folder, options));
    VKFACE_ASSIGN(std::unique_ptr<synth::SyntheticHeadset> headset,
                  synth::SyntheticHeadset::create(device, identity, conditions, synth::storedHeadsetOptions(0)));
    VKFACE_TRY(synth::writeTake(*writer, *headset, synth::takeOf(performance, conditions, 0)));
    return writer->finish();
}

class ShippedModelsTest : public vkface::testing::DeviceTest {};

TEST_F(ShippedModelsTest, TrackAHeldOutSubjectRenderedHereAsWellAsPublished) {
    std::ifstream in(kModels / "accuracy.json");
    ASSERT_TRUE(in) << "models/accuracy.json is missing: it publishes the shipped models' figures";
    const nlohmann::json published = nlohmann::json::parse(in);
    const nlohmann::json& clip = published.at("regression_clip");
    const nlohmann::json& margin = clip.at("margin");

    vkface::testing::TempDir dir("vkface-shipped");
    ASSERT_TRUE(renderClip(device(), dir / "clip", clip.at("held_out_identity").get<std::uint32_t>()));
    Result<ModelSet> models = loadModels(kModels);
    ASSERT_TRUE(models) << models.error().message;
    Result<synth::Dataset> dataset = synth::Dataset::open(dir / "clip");
    ASSERT_TRUE(dataset) << dataset.error().message;
    Result<Evaluation> e = evaluate(device(), *models, *dataset, dir / "clip", {});
    ASSERT_TRUE(e) << e.error().message;
    ASSERT_TRUE(e->mouth && e->eye && e->neutral);

    std::printf("regression clip (%llu mouth, %llu eye frames): mouth MAE %.5f (at rest %.5f, variance explained "
                "%.4f), eye MAE %.5f (at rest %.5f, explained %.4f), neutral accuracy %.4f\n",
                static_cast<unsigned long long>(e->mouth->frames), static_cast<unsigned long long>(e->eye->frames),
                e->mouth->maeClamped, e->mouth->atRest, e->mouth->explained, e->eye->maeClamped, e->eye->atRest,
                e->eye->explained, e->neutral->accuracy());

    const double relative = margin.at("relative").get<double>(), absolute = margin.at("absolute").get<double>();
    const auto bound = [&](const char* key) { return clip.at(key).get<double>() * (1 + relative) + absolute; };
    EXPECT_LE(e->mouth->maeClamped, bound("mouth_mae_clamped"));
    EXPECT_LE(e->eye->maeClamped, bound("eye_mae_clamped"));
    EXPECT_GE(e->neutral->accuracy(),
              clip.at("neutral_accuracy").get<double>() - margin.at("accuracy_points").get<double>() / 100);
    const double points = margin.at("explained_points").get<double>() / 100;
    EXPECT_GE(e->mouth->explained, clip.at("mouth_explained").get<double>() - points);
    EXPECT_GE(e->eye->explained, clip.at("eye_explained").get<double>() - points);
    EXPECT_GT(e->mouth->explained, 0) << "the mouth network explains none of the weights' variance";
    EXPECT_GT(e->eye->explained, 0) << "the eye network explains none of the weights' variance";
}

} // namespace
} // namespace vkface::train
