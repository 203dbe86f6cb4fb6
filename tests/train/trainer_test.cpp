#include "train/trainer.hpp"

#include "core/files.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>

namespace vkface::train {
namespace {

namespace fs = std::filesystem;

class TrainerTest : public vkface::testing::DeviceTest {
protected:
    // One tiny dataset for the suite: a training take and a held-out one (9 and 6 mouth frames).
    const fs::path& dataset() {
        static vkface::testing::TempDir dir("train_dataset");
        static const bool written = [&] {
            const Result<void> r =
                synth::testing::writeTestDataset(device(), dir / "set",
                                                 {synth::testing::testTake(31, synth::Split::Training, 0.3),
                                                  synth::testing::testTake(32, synth::Split::HeldOut, 0.2)});
            EXPECT_TRUE(r) << (r ? "" : r.error().message);
            return bool(r);
        }();
        EXPECT_TRUE(written);
        static const fs::path path = dir / "set";
        return path;
    }

    SampleSet samples(SequenceFilter filter, face::NetworkKind kind = face::NetworkKind::MouthExpression) {
        Result<synth::Dataset> d = synth::Dataset::open(dataset());
        EXPECT_TRUE(d) << d.error().message;
        Result<SampleSet> s = loadSamples(*d, kind, face::smallConfig(), filter);
        EXPECT_TRUE(s) << s.error().message;
        return s ? std::move(*s) : SampleSet{};
    }

    TrainOptions options(std::uint32_t epochs, const fs::path& checkpoint) {
        TrainOptions o;
        o.config = face::smallConfig();
        o.epochs = epochs;
        o.seed = 4;
        o.batch = 4;
        o.checkpoint = checkpoint;
        return o;
    }
};

TEST_F(TrainerTest, SamplesCarryTheirFramesAndTargets) {
    const SampleSet training = samples(SequenceFilter::Training);
    ASSERT_EQ(training.size(), 9u);
    EXPECT_EQ(training.outputs, face::outputCount(face::NetworkKind::MouthExpression));
    // Frame 5's t-3 is frame 2, decoded once though frames 2 and 5 are both samples.
    EXPECT_EQ(training.samples[5].previous, training.samples[2].frame);
    EXPECT_EQ(training.pixels.size(), 9 * training.frameBytes());
    const std::size_t jaw = *rig::indexOf("jawOpen");
    EXPECT_NEAR(training.target(4)[jaw], synth::testing::testMoment(4 / 30.0).weights[jaw], 1e-6);
    const SampleSet heldOut = samples(SequenceFilter::HeldOut, face::NetworkKind::Neutral);
    ASSERT_EQ(heldOut.size(), 6u);
    EXPECT_EQ(heldOut.target(0)[0], 1.0f - synth::testing::testMoment(0).neutral) << "expressive = 1 - neutral";
}

// A neutral network with the rest reference pairs each frame with a neutral frame of its own sequence, never
// itself: in the training take frames 0 and 1 are the neutral ones (testMoment), so each is the other's.
TEST_F(TrainerTest, SamplesOfARestNetworkPairEachFrameWithANeutralFrameOfItsSequence) {
    Result<synth::Dataset> d = synth::Dataset::open(dataset());
    ASSERT_TRUE(d) << d.error().message;
    face::NetworkConfig c = face::smallConfig();
    c.rest = true;
    Result<SampleSet> s = loadSamples(*d, face::NetworkKind::Neutral, c, SequenceFilter::Training);
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_EQ(s->size(), 9u);
    const rig::LabelTable& labels = d->labels(synth::Camera::Mouth);
    ASSERT_GE(labels.neutral[0], 0.5f);
    ASSERT_GE(labels.neutral[1], 0.5f);
    EXPECT_EQ(s->samples[0].previous, s->samples[1].frame);
    EXPECT_EQ(s->samples[1].previous, s->samples[0].frame);
    for (std::size_t i = 2; i < s->size(); ++i) {
        EXPECT_TRUE(s->samples[i].previous == s->samples[0].frame || s->samples[i].previous == s->samples[1].frame)
            << "sample " << i;
    }
    // The same pairs on every load.
    Result<SampleSet> again = loadSamples(*d, face::NetworkKind::Neutral, c, SequenceFilter::Training);
    ASSERT_TRUE(again);
    for (std::size_t i = 0; i < s->size(); ++i) {
        EXPECT_EQ(again->samples[i].previous, s->samples[i].previous);
    }
}

// Several datasets train together (one per recorded session): the second's samples follow the first's, pointing
// at their own frames; datasets of another camera are refused.
TEST_F(TrainerTest, SamplesOfSeveralDatasetsAppend) {
    SampleSet set = samples(SequenceFilter::Training);
    const SampleSet first = samples(SequenceFilter::Training);
    SampleSet more = samples(SequenceFilter::HeldOut);
    const SampleSet second = samples(SequenceFilter::HeldOut);
    ASSERT_TRUE(appendSamples(set, std::move(more)));
    ASSERT_EQ(set.size(), first.size() + second.size());
    ASSERT_EQ(set.pixels.size(), first.pixels.size() + second.pixels.size());
    const std::uint64_t bytes = set.frameBytes();
    for (std::size_t i = 0; i < second.size(); ++i) {
        const Sample& s = set.samples[first.size() + i];
        for (const auto& [got, want] :
             {std::pair{s.frame, second.samples[i].frame}, std::pair{s.previous, second.samples[i].previous}}) {
            ASSERT_TRUE(std::equal(set.pixels.begin() + std::ptrdiff_t(got * bytes),
                                   set.pixels.begin() + std::ptrdiff_t((got + 1) * bytes),
                                   second.pixels.begin() + std::ptrdiff_t(want * bytes)))
                << "sample " << i << " of the second dataset";
        }
        ASSERT_TRUE(std::equal(second.target(i).begin(), second.target(i).end(), set.target(first.size() + i).begin()));
    }
    SampleSet eye = samples(SequenceFilter::Training, face::NetworkKind::EyeExpression);
    const Result<void> mixed = appendSamples(set, std::move(eye));
    ASSERT_FALSE(mixed);
    EXPECT_NE(mixed.error().message.find("not stored alike"), std::string::npos) << mixed.error().message;
    EXPECT_EQ(set.size(), first.size() + second.size()) << "a refused append leaves the set as it was";
}

TEST_F(TrainerTest, TwoEpochsEqualOneAndAResumedOne) {
    vkface::testing::TempDir dir("train_resume");
    const SampleSet training = samples(SequenceFilter::Training);
    const SampleSet validation = samples(SequenceFilter::HeldOut);

    Result<std::unique_ptr<Trainer>> straight =
        Trainer::create(device(), options(2, dir / "straight"), training, &validation);
    ASSERT_TRUE(straight) << straight.error().message;
    Result<bool> ran = (*straight)->run({}, {});
    ASSERT_TRUE(ran && *ran);
    ASSERT_EQ((*straight)->history().size(), 2u);
    ASSERT_TRUE((*straight)->history()[1].validation);
    EXPECT_EQ((*straight)->history()[1].validation->samples, 6u);

    Result<std::unique_ptr<Trainer>> first = Trainer::create(device(), options(2, dir / "parts"), training, nullptr);
    ASSERT_TRUE(first);
    std::atomic<bool> stop{false};
    ran = (*first)->run(
        {}, [&](const EpochReport&) { stop = true; }, &stop);
    ASSERT_TRUE(ran);
    EXPECT_FALSE(*ran) << "stopped after the first epoch";
    Result<Checkpoint> checkpoint = readCheckpoint(dir / "parts");
    ASSERT_TRUE(checkpoint) << checkpoint.error().message;
    EXPECT_EQ(checkpoint->state.epochsDone, 1u);
    EXPECT_EQ(checkpoint->state.step, 2u); // 9 samples: two batches of 4
    TrainOptions resumed = options(2, dir / "parts");
    resumed.resume = std::move(*checkpoint);
    Result<std::unique_ptr<Trainer>> second = Trainer::create(device(), resumed, training, nullptr);
    ASSERT_TRUE(second) << second.error().message;
    ran = (*second)->run({}, {});
    ASSERT_TRUE(ran && *ran);

    Result<graph::Graph> a = (*straight)->network().exportGraph();
    Result<graph::Graph> b = (*second)->network().exportGraph();
    ASSERT_TRUE(a && b);
    for (const auto& [name, t] : a->initializers) {
        EXPECT_EQ(t.values, b->initializers.at(name).values) << name;
    }
    Result<std::vector<float>> ha = (*straight)->network().accumulators();
    Result<std::vector<float>> hb = (*second)->network().accumulators();
    ASSERT_TRUE(ha && hb);
    EXPECT_EQ(*ha, *hb) << "AdaGrad's accumulators";
    const Result<Checkpoint> last = readCheckpoint(dir / "parts");
    ASSERT_TRUE(last);
    EXPECT_EQ(last->state.epochsDone, 2u);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir / "parts"), fs::directory_iterator()), 2)
        << "state.bin and the last epoch's model, nothing older";
}

// vkface train --profile: one more step with every dispatch timed, which leaves the trained weights as they were
// (learning rate 0); the epoch's report splits its time into its parts.
TEST_F(TrainerTest, AProfiledStepTimesEveryKernelAndKeepsTheWeights) {
    const SampleSet training = samples(SequenceFilter::Training);
    Result<std::unique_ptr<Trainer>> t = Trainer::create(device(), options(1, {}), training, nullptr);
    ASSERT_TRUE(t) << t.error().message;
    Result<bool> ran = (*t)->run({}, {});
    ASSERT_TRUE(ran && *ran);
    const EpochReport& e = (*t)->history().at(0);
    EXPECT_GT(e.stepSeconds, 0.0);
    EXPECT_LE(e.recordSeconds, e.stepSeconds);
    EXPECT_LE(e.stagingSeconds + e.stepSeconds + e.readbackSeconds, e.seconds);
    EXPECT_GT(e.cpuSeconds, 0.0);

    Result<graph::Graph> before = (*t)->network().exportGraph();
    ASSERT_TRUE(before);
    Result<std::unique_ptr<Profiler>> profiler = Profiler::create(device(), 512, 1);
    ASSERT_TRUE(profiler) << profiler.error().message;
    const Result<void> profiled = (*t)->profileStep(**profiler);
    ASSERT_TRUE(profiled) << profiled.error().message;
    std::set<std::string> kernels;
    for (const KernelStats& k : (*profiler)->stats(0)) {
        kernels.insert(k.info.kernel);
    }
    for (const char* k : {"augment", "conv2d", "conv2d_weight_grad", "maxpool2d", "maxpool2d_backward",
                          "fully_connected_batched", "fully_connected_backward", "loss", "adagrad"}) {
        EXPECT_TRUE(kernels.count(k)) << k << " not timed";
    }
    Result<graph::Graph> after = (*t)->network().exportGraph();
    ASSERT_TRUE(after);
    for (const auto& [name, tensor] : before->initializers) {
        EXPECT_EQ(tensor.values, after->initializers.at(name).values) << name;
    }
}

TEST_F(TrainerTest, ADamagedOrForeignCheckpointIsRefusedNamingTheFile) {
    vkface::testing::TempDir dir("train_damage");
    const SampleSet training = samples(SequenceFilter::Training, face::NetworkKind::Neutral);
    TrainOptions o = options(1, dir / "cp");
    o.kind = face::NetworkKind::Neutral;
    Result<std::unique_ptr<Trainer>> t = Trainer::create(device(), o, training, nullptr);
    ASSERT_TRUE(t);
    ASSERT_TRUE((*t)->run({}, {}));
    ASSERT_TRUE(readCheckpoint(dir / "cp"));
    const fs::path state = dir / "cp" / "state.bin";
    const fs::path model = dir / "cp" / "model-epoch0001.onnx";
    ASSERT_TRUE(fs::exists(model));
    auto refusal = [&] {
        const Result<Checkpoint> c = readCheckpoint(dir / "cp");
        return c ? std::string("(accepted)") : c.error().message;
    };
    std::string bytes;
    {
        std::ifstream in(state, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    ASSERT_TRUE(replaceFile(state, std::string_view(bytes).substr(0, bytes.size() - 100)));
    EXPECT_NE(refusal().find(state.string() + ": truncated or damaged"), std::string::npos) << refusal();
    ASSERT_TRUE(replaceFile(state, std::string_view("PK\x03\x04 a zip file, not a checkpoint")));
    EXPECT_NE(refusal().find(state.string() + ": not a vkface training checkpoint"), std::string::npos) << refusal();

    ASSERT_TRUE(replaceFile(state, bytes));
    ASSERT_TRUE(readCheckpoint(dir / "cp"));
    std::string onnx;
    {
        std::ifstream in(model, std::ios::binary);
        onnx.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    onnx[onnx.size() / 2] ^= 1;
    ASSERT_TRUE(replaceFile(model, onnx));
    EXPECT_NE(refusal().find(model.string() + ": not the model"), std::string::npos) << refusal();
    fs::remove(model);
    EXPECT_NE(refusal().find(model.string()), std::string::npos) << refusal();

    // A checkpoint of one network does not resume another.
    onnx[onnx.size() / 2] ^= 1;
    ASSERT_TRUE(replaceFile(model, std::string_view(onnx)));
    Result<Checkpoint> good = readCheckpoint(dir / "cp");
    ASSERT_TRUE(good) << good.error().message;
    TrainOptions other = options(2, dir / "cp");
    other.resume = std::move(*good);
    const Result<std::unique_ptr<Trainer>> refused = Trainer::create(device(), other, training, nullptr);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("neutral network, not the mouth network"), std::string::npos)
        << refused.error().message;
}

} // namespace
} // namespace vkface::train
