#include "align/labels.hpp"
#include "rig/rig.hpp"

#include <gtest/gtest.h>

namespace vkface::align {
namespace {

std::string errorOf(std::string_view csv) {
    const Result<LabelTable> r = parseLabels(csv, "labels.csv");
    return r.ok() ? std::string("(parsed)") : r.error().message;
}

TEST(Labels, ReadsAnySubsetInAnyOrderAndWritesRigOrder) {
    const Result<LabelTable> t = parseLabels("frame,time,visemeAA,jawOpen,neutral\n"
                                             "0, 0.0 ,0.5,0.25,1\n"
                                             "1,0.0333333,1,0.75,0\r\n"
                                             "\n",
                                             "labels.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_EQ(t->rows(), 2u);
    ASSERT_EQ(t->shapes.size(), 2u);
    EXPECT_EQ(t->shapes[0], *rig::indexOf("jawOpen")); // jawOpen comes first in the rig
    EXPECT_EQ(t->shapes[1], *rig::indexOf("visemeAA"));
    EXPECT_FLOAT_EQ(t->weight(0, 0), 0.25f);
    EXPECT_FLOAT_EQ(t->weight(0, 1), 0.5f);
    EXPECT_FLOAT_EQ(t->neutral[1], 0.0f);

    const std::string text = formatLabels(t.value());
    EXPECT_EQ(text.substr(0, text.find('\n')), "frame,time,jawOpen,visemeAA,neutral");
    const Result<LabelTable> again = parseLabels(text, "again.csv");
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(again->weights, t->weights);
    EXPECT_EQ(again->frames, t->frames);
}

TEST(Labels, QuotedFieldsAsSpreadsheetsWriteThem) {
    const Result<LabelTable> t =
        parseLabels("\"frame\",\"time\",\"jawOpen\",\"neutral\"\r\n\"0\",\"0\",\"0.5\",\"1\"\r\n", "q.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_FLOAT_EQ(t->weight(0, 0), 0.5f);
}

TEST(Labels, TheWholeRigRoundTrips) {
    std::string csv = "frame,time";
    for (const rig::Blendshape& s : rig::shapes()) {
        csv += ",";
        csv += s.name;
    }
    csv += ",neutral\n0,0,";
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        csv += "0.5,";
    }
    csv += "0\n";
    const Result<LabelTable> t = parseLabels(csv, "all.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_EQ(t->shapes.size(), rig::kShapeCount);
    EXPECT_EQ(formatLabels(t.value()).substr(0, csv.find('\n')), csv.substr(0, csv.find('\n')));
}

TEST(Labels, BadFilesSayWhatIsWrong) {
    EXPECT_NE(errorOf("").find("empty label file"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,smile,neutral\n").find("unknown column 'smile'"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen\n0,0,0\n").find("needs frame, time, neutral"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,neutral\n0,0,0\n").find("at least one blendshape"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,jawOpen,neutral\n").find("appears twice"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,0.5\n").find("row 2 has 3 fields"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,abc,0\n").find("jawOpen = 'abc' is not a weight"),
              std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,1.5,0\n").find("not a weight in [0, 1]"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,nan,0\n").find("not a weight"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,x,0,0\n").find("time 'x'"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n1,0.1,0,0\n0,0.2,0,0\n").find("must increase"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n").find("no frames"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,0,2\n").find("neutral"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,\"0.5,0\n").find("not a valid CSV file"), std::string::npos);
}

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
