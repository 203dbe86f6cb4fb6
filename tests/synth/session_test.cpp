#include "synth/session.hpp"

#include "capture/replay.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkface::synth {
namespace {

namespace fs = std::filesystem;
using testing::testConditions;
using testing::testIdentity;
using testing::testTake;

class SyntheticSessionTest : public vkface::testing::DeviceTest {
protected:
    // Small cameras keep the test cheap; the format is the same at any size.
    static SessionWriteOptions smallCameras() {
        SessionWriteOptions o;
        o.cameras.mouth = {64, 48, 1.0f};
        o.cameras.eye = {32, 24, 1.0f};
        return o;
    }
    static align::Audio tone(double seconds) {
        align::Audio a;
        a.sampleRate = 16000;
        for (int i = 0; i < static_cast<int>(seconds * a.sampleRate); ++i) {
            a.samples.push_back(0.5f * static_cast<float>(std::sin(2 * M_PI * 220 * i / a.sampleRate)));
        }
        return a;
    }
    Result<void> write(const fs::path& folder) {
        return writeSession(device(), folder, testIdentity(61), testConditions(), testTake(61, Split::HeldOut, 0.3),
                            tone(0.3), smallCameras());
    }
    vkface::testing::TempDir dir_{"synth_session"};
};

TEST_F(SyntheticSessionTest, ReplaysAsARecordingWithFramesAudioAndImu) {
    ASSERT_TRUE(write(dir_ / "session"));
    Result<std::unique_ptr<capture::Replay>> replay = capture::openReplay(dir_ / "session", {.speed = 0});
    ASSERT_TRUE(replay) << replay.error().message;
    EXPECT_TRUE((*replay)->session.complete());

    capture::Frame frame;
    std::vector<std::int64_t> times;
    while (true) {
        Result<capture::SourceEvent> e = (*replay)->mouth->next(frame);
        ASSERT_TRUE(e) << e.error().message;
        if (*e == capture::SourceEvent::End) {
            break;
        }
        EXPECT_EQ(frame.width, 64u);
        EXPECT_EQ(frame.format, capture::PixelFormat::Rgb8);
        times.push_back(frame.timeNs);
    }
    ASSERT_EQ(times.size(), 9u);
    EXPECT_NEAR(static_cast<double>(times[3]) * 1e-9, 0.1, 1e-6);
    std::size_t eyeFrames = 0;
    while (*(*replay)->eye->next(frame) != capture::SourceEvent::End) {
        EXPECT_EQ(frame.format, capture::PixelFormat::Gray8);
        ++eyeFrames;
    }
    EXPECT_EQ(eyeFrames, 18u);

    // The head turns at 0.05 rad/s about +y (testMoment): the gyroscope says so, the accelerometer sees gravity.
    capture::ImuSample sample;
    std::size_t samples = 0;
    while (*(*replay)->imu->next(sample) == capture::SourceEvent::Frame) {
        EXPECT_NEAR(sample.gyro[1], 0.05f, 1e-3f);
        EXPECT_NEAR(sample.gyro[0], 0.0f, 1e-3f);
        EXPECT_NEAR(std::hypot(sample.accel[0], sample.accel[1], sample.accel[2]), 9.81f, 1e-3f);
        ++samples;
    }
    EXPECT_EQ(samples, 61u);

    capture::AudioChunk chunk;
    std::size_t audio = 0;
    while (*(*replay)->audio->next(chunk) == capture::SourceEvent::Frame) {
        EXPECT_EQ(chunk.sampleRate, 16000u);
        audio += chunk.frames();
    }
    EXPECT_EQ(audio, 4800u);
}

TEST_F(SyntheticSessionTest, AnExistingSessionFolderIsRefused) {
    ASSERT_TRUE(write(dir_ / "session"));
    EXPECT_FALSE(write(dir_ / "session"));
}

TEST_F(SyntheticSessionTest, ASessionAndItsLabelsBecomeADatasetTheReaderAccepts) {
    ASSERT_TRUE(write(dir_ / "session"));
    // Labels as `vkface align` writes them: 30 fps from the start of the audio.
    rig::LabelTable labels = rig::LabelTable::wholeRig();
    for (int k = 0; k < 9; ++k) {
        const Moment m = testing::testMoment(k / 30.0);
        labels.append(k, k / 30.0, m.weights, m.neutral);
    }
    FromSessionOptions options;
    options.identity = 61;
    options.split = Split::HeldOut;
    Result<FromSessionSummary> summary = datasetFromSession(dir_ / "session", labels, dir_ / "set", options);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->frames[0], 9u);
    EXPECT_EQ(summary->frames[1] + summary->skipped[1], 18u);
    EXPECT_LE(summary->skipped[1], 1u) << "only the eye frame past the last label's half frame";

    const Result<Dataset> d = Dataset::open(dir_ / "set");
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_EQ(d->frames(Camera::Mouth), 9u);
    EXPECT_EQ(d->splitOf(Camera::Mouth, 0), Split::HeldOut);
    EXPECT_EQ(d->identityOf(Camera::Eye, 0), 61u);
    const std::size_t jaw = *rig::indexOf("jawOpen");
    EXPECT_NEAR(d->labels(Camera::Mouth).weight(5, jaw), labels.weight(5, jaw), 1e-6);
    // An eye frame between two label rows reads between them.
    const double expected = 0.5 * (labels.weight(2, jaw) + labels.weight(3, jaw));
    EXPECT_NEAR(d->labels(Camera::Eye).weight(5, jaw), expected, 1e-5);
    const Result<renderer::Image> image = d->image(Camera::Mouth, 4);
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, storedLayout(Camera::Mouth).width);
    EXPECT_TRUE(d->verify());
}

} // namespace
} // namespace vkface::synth
