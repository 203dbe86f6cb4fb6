// A short recorded session for the live pipeline's tests, and the pipeline options they share: lavapipe, the
// small network configuration, a small render.
#pragma once

#include "live/pipeline.hpp"

#include <filesystem>
#include <vector>

namespace vkface::testing {

constexpr int kMouthFrames = 12;

// Breaks in a recorded session's streams.
struct SessionBreaks {
    int mouthGapBefore = -1; // a gap record (a lost camera) before this mouth frame
    int jumpAt = -1;         // from this mouth frame on (and the eye frames and IMU samples of its time), all
    std::int64_t jumpNs = 0; // times later by this much
};

// kMouthFrames mouth frames (80x60 RGB) at 30 fps, twice as many eye frames (40x30 gray) at 60 fps, every
// other one at a mouth frame's time, and IMU samples at 120 Hz.
void recordLiveSession(const std::filesystem::path& folder, const SessionBreaks& breaks = {});

live::PipelineOptions livePipelineOptions();

// A weights CSV read back through the labels format's reader (rig/labels.hpp), all 57 shapes per row.
struct WeightRow {
    long frame = 0;
    double time = 0;
    std::vector<float> weights;
    bool neutral = false;
};
Result<std::vector<WeightRow>> readWeightRows(const std::filesystem::path& path);

} // namespace vkface::testing
