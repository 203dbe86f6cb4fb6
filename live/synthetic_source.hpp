// The embedded default of `vkface run`: a held-out synthetic user (synth/performance.hpp) performing
// sentences, expressions, blinks and head motion, seen by the headset's mouth camera (30 fps) and eye camera
// (60 fps) through SyntheticHeadset, with the true weights and head rotation known for scoring.
//
// The headset renders on a device context of its own: it stands in for camera hardware, so the pipeline's
// device can be lost and replaced without the "cameras" going with it. Paced, each camera renders its frame
// when it falls due on the session clock; when rendering falls behind, the frames due meanwhile are skipped
// (counted as lost by the camera, as a real camera would lose them) and the newest is rendered.
#pragma once

#include "engine/device.hpp"
#include "live/sources.hpp"

#include <cstdint>

namespace vkface::live {

struct SyntheticOptions {
    std::uint32_t subject = 0; // the index of the held-out identity (synth::identitySeed(HeldOut, subject))
    double seconds = 25;       // how much of the performance to play
    bool paced = true;         // false: every frame in turn, as fast as the pipeline reads them
    DeviceOptions device;      // the headset's own device
    std::uint32_t mouthWidth = 640, mouthHeight = 480;
    std::uint32_t eyeWidth = 320, eyeHeight = 240;
};

// A few Harvard sentences (IEEE 1969), built in so that the default needs no data files.
const std::vector<std::string>& builtInSentences();

Result<LiveSources> openSyntheticSources(const SyntheticOptions& options);

} // namespace vkface::live
