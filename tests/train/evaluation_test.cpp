#include "train/evaluation.hpp"

#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "face/face_model.hpp"
#include "face/rest_reference.hpp"
#include "tests/support/cpu_reference.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace vkface::train {
namespace {

namespace fs = std::filesystem;
using face::NetworkKind;
using synth::Camera;
using synth::Split;

// A training identity and a held-out one, a fraction of a second each (about a dozen mouth frames).
Result<void> writeDataset(DeviceContext& device, const fs::path& folder, synth::DatasetOptions options = {}) {
    return synth::testing::writeTestDataset(
        device, folder,
        {synth::testing::testTake(3, Split::Training, 0.2), synth::testing::testTake(4, Split::HeldOut, 0.4)}, options);
}

Result<void> writeModels(const fs::path& folder) {
    fs::create_directories(folder);
    VKFACE_ASSIGN(face::FaceNetworks n, face::buildFaceNetworks(face::smallConfig(), 5));
    VKFACE_TRY(saveOnnx(n.mouth, folder / "mouth.onnx"));
    VKFACE_TRY(saveOnnx(n.neutral, folder / "neutral.onnx"));
    return saveOnnx(n.eye, folder / "eye.onnx");
}

class EvaluationTest : public vkface::testing::DeviceTest {
protected:
    void SetUp() override {
        ASSERT_TRUE(writeDataset(device(), dir_ / "set"));
        ASSERT_TRUE(writeModels(dir_ / "models"));
    }
    Result<Evaluation> run(const fs::path& model, const fs::path& dataset, EvaluationOptions options = {}) {
        VKFACE_ASSIGN(const ModelSet models, loadModels(model));
        VKFACE_ASSIGN(const synth::Dataset d, synth::Dataset::open(dataset));
        return evaluate(device(), models, d, dataset, options);
    }
    std::string error(const fs::path& model, const fs::path& dataset) {
        const Result<Evaluation> e = run(model, dataset);
        EXPECT_FALSE(e);
        return e ? std::string() : e.error().message;
    }
    vkface::testing::TempDir dir_{"vkface-eval"};
};

// One network run frame by frame (batch 1) on inputs from the double-precision preprocessing reference.
class FrameByFrame {
public:
    FrameByFrame(DeviceContext& device, const graph::Graph& g, const synth::Dataset& d, Camera camera)
        : dataset_(&d)
        , camera_(camera) {
        kind_ = *face::networkKind(g);
        config_ = *face::networkConfig(g);
        twoFrames_ = std::any_of(g.inputs.begin(), g.inputs.end(),
                                 [](const graph::ValueInfo& v) { return v.name == face::frameInput(true, true); });
        network_ = std::move(*Network::create(device, g, {}));
    }
    std::vector<float> outputs(std::uint64_t frame) {
        const std::uint32_t channels = synth::storedChannels(camera_);
        const synth::StoredLayout l = dataset_->layout(camera_);
        const ops::FrameLayout layout{channels == 3 ? ops::PixelFormat::Rgb8 : ops::PixelFormat::Gray8, l.width,
                                      l.height, 0, 0};
        for (bool previous : {false, true}) {
            if (previous && !twoFrames_) {
                continue;
            }
            const std::uint64_t index = previous ? dataset_->previous(camera_, frame, config_.frameOffset) : frame;
            const renderer::Image image = *dataset_->image(camera_, index);
            for (bool large : {true, false}) {
                ops::PreprocessConfig c{layout.format, large ? config_.largeWidth : config_.smallWidth,
                                        large ? config_.largeHeight : config_.smallHeight, channels, true};
                const testing::Reference ref = testing::preprocessReference(
                    c, layout, {l.fieldX, l.fieldY, l.fieldWidth, l.fieldHeight}, {}, image.pixels);
                const std::vector<float> values(ref.value.begin(), ref.value.end());
                EXPECT_TRUE(network_->setInput(face::frameInput(previous, large), values));
            }
        }
        EXPECT_TRUE(network_->run());
        return *network_->readOutput(face::networkOutput(kind_));
    }

private:
    const synth::Dataset* dataset_;
    Camera camera_;
    NetworkKind kind_{};
    face::NetworkConfig config_;
    bool twoFrames_ = false;
    std::unique_ptr<Network> network_;
};

std::vector<std::uint64_t> heldOutFrames(const synth::Dataset& d, Camera camera) {
    std::vector<std::uint64_t> out;
    for (std::uint64_t i = 0; i < d.frames(camera); ++i) {
        if (d.splitOf(camera, i) == Split::HeldOut) {
            out.push_back(i);
        }
    }
    return out;
}

constexpr double kTolerance = 2e-4; // the one-pass filter against the reference, batch 16 against batch 1

TEST_F(EvaluationTest, ErrorsAreThoseOfTheNetworksRunFrameByFrame) {
    EvaluationOptions options;
    options.batch = 5; // the held-out frames do not fill the last batch
    const Result<Evaluation> e = run(dir_ / "models", dir_ / "set", options);
    ASSERT_TRUE(e) << e.error().message;
    const synth::Dataset d = *synth::Dataset::open(dir_ / "set");
    const face::FaceNetworks n = *face::buildFaceNetworks(face::smallConfig(), 5);

    const std::vector<std::uint64_t> mouthFrames = heldOutFrames(d, Camera::Mouth);
    ASSERT_EQ(e->mouthFrames.frames, mouthFrames);
    ASSERT_GT(mouthFrames.size(), options.batch);
    FrameByFrame mouth(device(), n.mouth, d, Camera::Mouth), neutral(device(), n.neutral, d, Camera::Mouth);
    std::vector<double> sum(50), clampedSum(50), gatedSum(50), restSum(50), truthSum(50), truthSquares(50),
        squaredError(50);
    double neutralUngated = 0, neutralGated = 0;
    std::uint64_t correct = 0, neutralCount = 0;
    for (std::uint64_t f : mouthFrames) {
        const std::vector<float> weights = mouth.outputs(f);
        const float logit = neutral.outputs(f)[0];
        const std::vector<float> truth = d.labels(Camera::Mouth).rigWeights(f);
        const bool isNeutral = d.labels(Camera::Mouth).neutral[f] >= 0.5f;
        correct += (logit > 0) != isNeutral;
        const double gate = 1 / (1 + std::exp(-double(logit)));
        double ungated = 0, gated = 0;
        for (int s = 0; s < 50; ++s) {
            sum[s] += std::abs(weights[s] - truth[s]);
            clampedSum[s] += std::abs(std::clamp(weights[s], 0.0f, 1.0f) - truth[s]);
            restSum[s] += std::abs(truth[s]);
            truthSum[s] += truth[s];
            truthSquares[s] += double(truth[s]) * truth[s];
            squaredError[s] += std::pow(std::clamp(weights[s], 0.0f, 1.0f) - truth[s], 2);
            const double delivered = gate * std::clamp(double(weights[s]), 0.0, 1.0); // the gate clamps
            gatedSum[s] += std::abs(delivered - truth[s]);
            ungated += std::abs(weights[s] - truth[s]) / 50;
            gated += std::abs(delivered - truth[s]) / 50;
        }
        if (isNeutral) {
            ++neutralCount;
            neutralUngated += ungated;
            neutralGated += gated;
        }
    }
    ASSERT_TRUE(e->mouth && e->neutral && e->gate && e->eye);
    ASSERT_EQ(e->mouth->shapes.size(), 50u);
    const double frames = static_cast<double>(mouthFrames.size());
    std::map<rig::Group, std::pair<double, int>> groups;
    double clamped = 0;
    for (int s = 0; s < 50; ++s) {
        EXPECT_EQ(e->mouth->shapes[s].name, rig::shapes()[s].name);
        EXPECT_NEAR(e->mouth->shapes[s].mae, sum[s] / frames, kTolerance) << rig::shapes()[s].name;
        EXPECT_NEAR(*e->mouth->shapes[s].gatedMae, gatedSum[s] / frames, kTolerance) << rig::shapes()[s].name;
        groups[rig::shapes()[s].group].first += sum[s] / frames;
        clamped += clampedSum[s] / frames / 50;
        ++groups[rig::shapes()[s].group].second;
    }
    EXPECT_NEAR(e->mouth->maeClamped, clamped, kTolerance);
    // The floor (answering 0) and the share of the labels' variance explained, from their definitions.
    double rest = 0, deviation = 0, squares = 0;
    for (int s = 0; s < 50; ++s) {
        rest += restSum[s] / frames / 50;
        deviation += truthSquares[s] - truthSum[s] * truthSum[s] / frames;
        squares += squaredError[s];
    }
    EXPECT_NEAR(e->mouth->atRest, rest, kTolerance);
    ASSERT_GT(deviation, 0);
    EXPECT_NEAR(e->mouth->explained, 1 - squares / deviation, 1e-4);
    EXPECT_LT(e->mouth->maeClamped, e->mouth->mae); // random weights: many outputs lie outside [0, 1]
    ASSERT_EQ(e->mouth->groups.size(), 3u);         // speech, tongue, FACS mouth
    for (const GroupError& g : e->mouth->groups) {
        EXPECT_EQ(static_cast<int>(g.shapes), groups[g.group].second);
        EXPECT_NEAR(g.mae, groups[g.group].first / groups[g.group].second, kTolerance) << rig::groupName(g.group);
    }
    EXPECT_EQ(e->neutral->frames, mouthFrames.size());
    EXPECT_EQ(e->neutral->truePositives + e->neutral->trueNegatives, correct);
    ASSERT_GT(neutralCount, 0u); // the test take rests its jaw now and then
    EXPECT_EQ(e->gate->neutralFrames.frames, neutralCount);
    EXPECT_NEAR(e->gate->neutralFrames.ungated, neutralUngated / neutralCount, kTolerance);
    EXPECT_NEAR(e->gate->neutralFrames.gated, neutralGated / neutralCount, kTolerance);

    const std::vector<std::uint64_t> eyeFrames = heldOutFrames(d, Camera::Eye);
    ASSERT_EQ(e->eyeFrames.frames, eyeFrames);
    FrameByFrame eye(device(), n.eye, d, Camera::Eye);
    std::vector<double> eyeSum(7);
    for (std::uint64_t f : eyeFrames) {
        const std::vector<float> weights = eye.outputs(f);
        const std::vector<float> truth = d.labels(Camera::Eye).rigWeights(f);
        for (int s = 0; s < 7; ++s) {
            eyeSum[s] += std::abs(weights[s] - truth[50 + s]);
        }
    }
    ASSERT_EQ(e->eye->shapes.size(), 7u);
    ASSERT_EQ(e->eye->groups.size(), 1u);
    double eyeMae = 0;
    for (int s = 0; s < 7; ++s) {
        EXPECT_EQ(e->eye->shapes[s].name, rig::shapes()[50 + s].name);
        EXPECT_NEAR(e->eye->shapes[s].mae, eyeSum[s] / eyeFrames.size(), kTolerance);
        eyeMae += eyeSum[s] / eyeFrames.size() / 7;
    }
    EXPECT_NEAR(e->eye->groups[0].mae, eyeMae, kTolerance);
    EXPECT_NEAR(e->eye->mae, eyeMae, kTolerance);
}

// A neutral network with the wearer's rest reference is run as the live model runs it: through its sequence
// frame by frame, the reference started on the first frame and moved toward the frames it calls neutral
// (face/rest_reference.hpp), whatever frames the evaluation samples; its logits are the gate's.
TEST_F(EvaluationTest, ARestNeutralNetworkRunsThroughItsSequenceAsTheLiveModel) {
    face::NetworkConfig c = face::smallConfig();
    c.rest = true;
    const Result<graph::Graph> rest = face::buildNetwork(NetworkKind::Neutral, c, 9);
    ASSERT_TRUE(rest) << rest.error().message;
    fs::create_directories(dir_ / "rest");
    ASSERT_TRUE(saveOnnx(*rest, dir_ / "rest" / "neutral.onnx"));
    fs::copy_file(dir_ / "models" / "mouth.onnx", dir_ / "rest" / "mouth.onnx");
    fs::copy_file(dir_ / "models" / "eye.onnx", dir_ / "rest" / "eye.onnx");
    const synth::Dataset d = *synth::Dataset::open(dir_ / "set");
    const std::vector<std::uint64_t> frames = heldOutFrames(d, Camera::Mouth);
    const synth::StoredLayout l = d.layout(Camera::Mouth);
    const ops::FrameLayout layout{ops::PixelFormat::Rgb8, l.width, l.height, 0, 0};
    std::unique_ptr<Network> network = std::move(*Network::create(device(), *rest, {}));
    // Threshold 0 as shipped, and one that calls every frame neutral, so that the reference moves each frame.
    for (const float threshold : {0.0f, -1e9f}) {
        SCOPED_TRACE(threshold);
        EvaluationOptions options;
        options.batch = 5;
        options.rest.threshold = threshold;
        const Result<Evaluation> e = run(dir_ / "rest", dir_ / "set", options);
        ASSERT_TRUE(e) << e.error().message;
        ASSERT_TRUE(e->neutral && e->gate);
        ASSERT_EQ(e->mouthFrames.frames, frames);
        std::map<std::string, std::vector<float>> reference;
        face::RestReferenceState state;
        std::uint64_t moved = 0;
        for (std::size_t i = 0; i < frames.size(); ++i) {
            const renderer::Image image = *d.image(Camera::Mouth, frames[i]);
            std::map<std::string, std::vector<float>> x;
            for (bool large : {true, false}) {
                ops::PreprocessConfig pc{layout.format, large ? c.largeWidth : c.smallWidth,
                                         large ? c.largeHeight : c.smallHeight, 3, true};
                const testing::Reference ref = testing::preprocessReference(
                    pc, layout, {l.fieldX, l.fieldY, l.fieldWidth, l.fieldHeight}, {}, image.pixels);
                x[face::restInput(large)].assign(ref.value.begin(), ref.value.end());
                if (state.restart) {
                    reference[face::restInput(large)] = x[face::restInput(large)];
                }
                ASSERT_TRUE(network->setInput(face::frameInput(false, large), x[face::restInput(large)]));
                ASSERT_TRUE(network->setInput(face::restInput(large), reference[face::restInput(large)]));
            }
            ASSERT_TRUE(network->run());
            const float logit = (*network->readOutput(face::networkOutput(NetworkKind::Neutral)))[0];
            EXPECT_NEAR(e->mouthFrames.logits[i], logit, 1e-3 + 1e-3 * std::abs(logit)) << "frame " << frames[i];
            if (face::calledNeutral(logit, options.rest)) {
                ++moved;
                for (auto& [name, r] : reference) {
                    face::moveRestReference(r, x[name], options.rest);
                }
            }
            face::advanceRestState(logit, options.rest, state);
        }
        if (threshold < 0) {
            EXPECT_EQ(moved, frames.size());
        }
        // A sample of the frames gets the logits those frames have in the whole run.
        options.maxFrames = 4;
        const Result<Evaluation> sampled = run(dir_ / "rest", dir_ / "set", options);
        ASSERT_TRUE(sampled) << sampled.error().message;
        ASSERT_EQ(sampled->mouthFrames.frames.size(), 4u);
        for (std::size_t i = 0; i < 4; ++i) {
            const auto at = std::find(frames.begin(), frames.end(), sampled->mouthFrames.frames[i]) - frames.begin();
            EXPECT_FLOAT_EQ(sampled->mouthFrames.logits[i], e->mouthFrames.logits[at]);
        }
    }
}

// The shipped kind of neutral network alone (vkface eval --model neutral.onnx): the rest pass is all there is to
// run, and the evaluation returns its figure.
TEST_F(EvaluationTest, ARestNeutralNetworkFileIsEvaluatedAlone) {
    face::NetworkConfig c = face::smallConfig();
    c.rest = true;
    const Result<graph::Graph> rest = face::buildNetwork(NetworkKind::Neutral, c, 9);
    ASSERT_TRUE(rest) << rest.error().message;
    ASSERT_TRUE(saveOnnx(*rest, dir_ / "neutral-rest.onnx"));
    const Result<Evaluation> e = run(dir_ / "neutral-rest.onnx", dir_ / "set");
    ASSERT_TRUE(e) << e.error().message;
    ASSERT_TRUE(e->neutral);
    EXPECT_FALSE(e->mouth || e->eye || e->gate);
    EXPECT_EQ(e->neutral->frames, e->mouthFrames.logits.size());
    EXPECT_GT(e->neutral->frames, 0u);
}

TEST_F(EvaluationTest, TheJsonHoldsEveryFigure) {
    const Result<Evaluation> e = run(dir_ / "models", dir_ / "set");
    ASSERT_TRUE(e) << e.error().message;
    const nlohmann::json j = toJson(*e);
    EXPECT_EQ(j.at("split"), "held-out");
    EXPECT_EQ(j.at("model"), (dir_ / "models").string());
    EXPECT_EQ(j.at("weights_in_range"), e->weightsInRange());
    ASSERT_EQ(j.at("mouth").at("shapes").size(), 50u);
    ASSERT_EQ(j.at("eye").at("shapes").size(), 7u);
    for (const char* group : {"speech", "tongue", "facs-mouth"}) {
        EXPECT_TRUE(j.at("mouth").at("groups").at(group).at("mae").is_number()) << group;
        EXPECT_TRUE(j.at("mouth").at("groups").at(group).at("gated_mae").is_number()) << group;
        EXPECT_TRUE(j.at("mouth").at("groups").at(group).at("mae_clamped").is_number()) << group;
    }
    EXPECT_EQ(j.at("eye").at("groups").at("eye").at("shapes"), 7);
    EXPECT_DOUBLE_EQ(j.at("mouth").at("mae").get<double>(), e->mouth->mae);
    EXPECT_DOUBLE_EQ(j.at("mouth").at("mae_clamped").get<double>(), e->mouth->maeClamped);
    EXPECT_DOUBLE_EQ(j.at("mouth").at("at_rest_mae").get<double>(), e->mouth->atRest);
    EXPECT_DOUBLE_EQ(j.at("eye").at("explained_variance").get<double>(), e->eye->explained);
    // The test take's frames lie in no script segment: they count as unlabelled.
    EXPECT_EQ(j.at("mouth").at("segments").at("unlabelled").at("frames"), e->mouthFrames.frames.size());
    EXPECT_EQ(j.at("mouth").at("shapes").at(0).at("name"), std::string(rig::shapes()[0].name));
    EXPECT_EQ(j.at("eye").at("shapes").at(6).at("name"), std::string(rig::shapes()[56].name));
    EXPECT_EQ(j.at("mouth").at("range").at("values"), 50 * e->mouthFrames.frames.size());
    EXPECT_DOUBLE_EQ(j.at("neutral").at("accuracy").get<double>(), e->neutral->accuracy());
    EXPECT_EQ(j.at("neutral").at("frames"), e->mouthFrames.frames.size());
    for (const char* part : {"neutral_frames", "expressive_frames", "all_frames"}) {
        for (const char* field : {"frames", "mae_ungated", "mae_gated"}) {
            EXPECT_TRUE(j.at("gate").at(part).at(field).is_number()) << part << "." << field;
        }
    }
    EXPECT_EQ(j.at("gate").at("all_frames").at("frames"), e->mouthFrames.frames.size());
    EXPECT_EQ(j.at("gate").at("alpha"), 1.0);
    const std::string table = formatReport(*e);
    for (const char* text : {"tongue", "facs-mouth", "accuracy", "gated", "jawOpen", "eyeBlinkLeft"}) {
        EXPECT_NE(table.find(text), std::string::npos) << text;
    }
}

// A folder asked for some of its networks need not hold the others (an ablation's mouth and neutral networks).
TEST_F(EvaluationTest, AFolderGivesOnlyTheNetworksAskedFor) {
    const fs::path partial = dir_ / "partial";
    fs::create_directories(partial);
    fs::copy_file(dir_ / "models" / "mouth.onnx", partial / "mouth.onnx");
    fs::copy_file(dir_ / "models" / "neutral.onnx", partial / "neutral.onnx");
    const std::vector<NetworkKind> wanted{NetworkKind::MouthExpression, NetworkKind::Neutral};
    const Result<ModelSet> models = loadModels(partial, wanted);
    ASSERT_TRUE(models) << models.error().message;
    ASSERT_EQ(models->networks.size(), 2u);
    EXPECT_TRUE(models->find(NetworkKind::MouthExpression) && models->find(NetworkKind::Neutral));
    const Result<ModelSet> all = loadModels(partial);
    ASSERT_FALSE(all);
    EXPECT_NE(all.error().message.find("eye.onnx"), std::string::npos) << all.error().message;
}

TEST_F(EvaluationTest, OneNetworkFileIsEvaluatedAlone) {
    EvaluationOptions options;
    options.split = EvalSplit::All;
    const Result<Evaluation> e = run(dir_ / "models" / "eye.onnx", dir_ / "set", options);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_FALSE(e->mouth || e->neutral || e->gate);
    ASSERT_TRUE(e->eye);
    const synth::Dataset d = *synth::Dataset::open(dir_ / "set");
    EXPECT_EQ(e->eye->frames, d.frames(Camera::Eye));
    EXPECT_TRUE(toJson(*e).at("mouth").is_null());
}

TEST_F(EvaluationTest, AModelOfTheWrongKindIsRefusedByName) {
    fs::copy_file(dir_ / "models" / "eye.onnx", dir_ / "models" / "mouth.onnx", fs::copy_options::overwrite_existing);
    const std::string message = error(dir_ / "models", dir_ / "set");
    EXPECT_NE(message.find((dir_ / "models" / "mouth.onnx").string()), std::string::npos) << message;
    EXPECT_NE(message.find("eye network"), std::string::npos) << message;
}

TEST_F(EvaluationTest, InputsThatDoNotFitTheConfigurationAreRefusedByName) {
    graph::Graph g = *face::buildNetwork(NetworkKind::MouthExpression, face::smallConfig(), 1);
    g.metadata[graph::kMetaNetwork] = "eye"; // an RGB network that says it reads the gray eye camera
    ASSERT_TRUE(saveOnnx(g, dir_ / "liar.onnx"));
    std::string message = error(dir_ / "liar.onnx", dir_ / "set");
    EXPECT_NE(message.find((dir_ / "liar.onnx").string()), std::string::npos) << message;
    EXPECT_NE(message.find("frame_t.large"), std::string::npos) << message;

    face::NetworkConfig wider = face::smallConfig();
    wider.largeWidth = 64;
    g = *face::buildNetwork(NetworkKind::MouthExpression, face::smallConfig(), 1);
    g.metadata[graph::kMetaConfig] = face::toJson(wider);
    ASSERT_TRUE(saveOnnx(g, dir_ / "wider.onnx"));
    message = error(dir_ / "wider.onnx", dir_ / "set");
    EXPECT_NE(message.find((dir_ / "wider.onnx").string()), std::string::npos) << message;
    EXPECT_NE(message.find("Nx3x58x64"), std::string::npos) << message;
}

TEST_F(EvaluationTest, ADatasetWithoutTheCameraOrTheSplitIsRefused) {
    synth::DatasetOptions mouthOnly;
    mouthOnly.eye = false;
    ASSERT_TRUE(writeDataset(device(), dir_ / "mouth-only", mouthOnly));
    std::string message = error(dir_ / "models", dir_ / "mouth-only");
    EXPECT_NE(message.find((dir_ / "mouth-only").string()), std::string::npos) << message;
    EXPECT_NE(message.find("no eye camera"), std::string::npos) << message;
    EXPECT_NE(message.find("eye.onnx"), std::string::npos) << message;

    ASSERT_TRUE(synth::testing::writeTestDataset(device(), dir_ / "training-only",
                                                 {synth::testing::testTake(6, Split::Training, 0.1)}));
    message = error(dir_ / "models" / "mouth.onnx", dir_ / "training-only");
    EXPECT_NE(message.find("no held-out frames"), std::string::npos) << message;
}

TEST(EvalSplit, NamesRoundTrip) {
    for (EvalSplit s : {EvalSplit::HeldOut, EvalSplit::Training, EvalSplit::All}) {
        EXPECT_EQ(*evalSplitByName(evalSplitName(s)), s);
    }
    EXPECT_FALSE(evalSplitByName("test"));
}

} // namespace
} // namespace vkface::train
