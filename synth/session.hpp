// The paper's data path (Section 4) on synthetic subjects: a performance written as a recorded session in
// the format `vkface record` writes (capture/session.hpp), so that alignment and dataset making run on it as
// on a real recording; and the step after `vkface align`: a session plus its labels turned into a dataset.
#pragma once

#include "align/audio.hpp"
#include "engine/device.hpp"
#include "rig/labels.hpp"
#include "synth/dataset.hpp"

#include <filesystem>

namespace vkface::synth {

struct SessionWriteOptions {
    HeadsetOptions cameras;   // the cameras' own sizes by default
    double imuRate = 200;     // samples per second
    double audioChunk = 0.01; // seconds per audio record
};

// Renders `take` as `identity` in `conditions` into a new session folder (it must not exist): mouth frames
// (RGB) at 30 fps, eye frames (gray) at 60 fps, IMU samples from the head's motion (the gyroscope's angular
// velocity in the head frame, the accelerometer's gravity), `audio` as 16-bit chunks, all on one clock from
// 0, and the manifest marked complete.
Result<void> writeSession(DeviceContext& device, const std::filesystem::path& folder, const Identity& identity,
                          const SessionConditions& conditions, const Take& take, const align::Audio& audio,
                          const SessionWriteOptions& options = {});

struct FromSessionOptions {
    DatasetOptions dataset;
    std::uint32_t identity = 0; // who was recorded (0: unnamed)
    Split split = Split::Training;
};

struct FromSessionSummary {
    std::array<std::uint64_t, 2> frames{};  // per Camera: written
    std::array<std::uint64_t, 2> skipped{}; // per Camera: outside the labels' time span
};

// A session's camera frames with `labels` (timed from the start of the session's audio, as `vkface align`
// writes them; from its first mouth frame without audio) as a one-sequence dataset. Each frame is shrunk
// to the stored field and the margin repeats its edge; its label is interpolated at its time. Frames outside
// the labels' span are left out and counted.
Result<FromSessionSummary> datasetFromSession(const std::filesystem::path& session, const rig::LabelTable& labels,
                                              const std::filesystem::path& folder, const FromSessionOptions& options);

} // namespace vkface::synth
