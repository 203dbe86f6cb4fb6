#include "align/labels.hpp"
#include "rig/rig.hpp"

#include <gtest/gtest.h>

namespace vkface::align {
namespace {

// An alignment that maps subject time t to reference time 2t (the subject speaks twice as fast).
Alignment doublePace(double referenceSeconds) {
    Alignment a;
    a.referenceDuration = referenceSeconds;
    a.subjectDuration = referenceSeconds / 2;
    a.subjectToReference = TimeMap::fromKnots({0, a.subjectDuration}, {0, referenceSeconds}).value();
    return a;
}

LabelTable ramp(std::size_t frames, double fps) {
    LabelTable t;
    t.shapes = {*rig::indexOf("jawOpen")};
    for (std::size_t f = 0; f < frames; ++f) {
        t.frames.push_back(static_cast<long>(f));
        t.times.push_back(static_cast<double>(f) / fps);
        t.weights.push_back(static_cast<float>(f) / static_cast<float>(frames - 1));
        t.neutral.push_back(f < frames / 2 ? 1.0f : 0.0f);
    }
    return t;
}

TEST(Transfer, InterpolatesAlongTheMapAtTheSubjectFrameRate) {
    const LabelTable reference = ramp(61, 30); // 2 s at 30 fps, jawOpen rising 0 → 1
    TransferOptions options;
    options.fps = 60;
    const Result<LabelTable> out = transferLabels(reference, doublePace(61 / 30.0), options);
    ASSERT_TRUE(out.ok()) << out.error().message;
    ASSERT_EQ(out->rows(), 61u); // 1.0167 s of subject at 60 fps
    for (std::size_t k = 0; k < out->rows(); ++k) {
        EXPECT_NEAR(out->times[k], k / 60.0, 1e-12);
        // Subject time k/60 reads reference time k/30, i.e. reference frame k.
        EXPECT_NEAR(out->weight(k, 0), reference.weight(k, 0), 1e-5) << "frame " << k;
        EXPECT_EQ(out->neutral[k], reference.neutral[k]);
    }
}

TEST(Transfer, RejectsReferenceLabelsOfTheWrongLength) {
    const LabelTable half = ramp(30, 30);        // 1 s of labels ...
    const Alignment alignment = doublePace(2.0); // ... for 2 s of reference audio
    const Result<LabelTable> out = transferLabels(half, alignment, {});
    ASSERT_FALSE(out.ok());
    EXPECT_NE(out.error().message.find("the reference labels have 30 frames"), std::string::npos)
        << out.error().message;
    EXPECT_NE(out.error().message.find("60 frames"), std::string::npos) << out.error().message;

    TransferOptions wrongRate; // 60 frames read as 60 fps cover only half the audio
    wrongRate.referenceFps = 60;
    EXPECT_FALSE(transferLabels(ramp(60, 30), alignment, wrongRate).ok());
    EXPECT_TRUE(transferLabels(ramp(61, 30), alignment, {}).ok());
}

TEST(Transfer, RejectsASubjectFrameCountThatDisagreesWithItsAudio) {
    TransferOptions options;
    options.frames = 100; // the subject's audio lasts 1 s: 30 frames
    const Result<LabelTable> out = transferLabels(ramp(61, 30), doublePace(2.0), options);
    ASSERT_FALSE(out.ok());
    EXPECT_NE(out.error().message.find("the subject has 100 video frames"), std::string::npos);
    options.frames = 31;
    const Result<LabelTable> ok = transferLabels(ramp(61, 30), doublePace(2.0), options);
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(ok->rows(), 31u);
}

} // namespace
} // namespace vkface::align
