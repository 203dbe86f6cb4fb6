// Where the synthetic subject looks: the eyes' movement as people make it, fixations joined by saccades.
//
//   fixations  the gaze rests on a point for 0.15 s to about 2 s (most 0.2-0.8 s, faster subjects shorter),
//              drifting slowly (a few tenths of a degree) while it rests
//   saccades   quick jumps between fixations with the "main sequence" of human saccades: duration
//              21 ms + 2.2 ms per degree of amplitude, a smooth (minimum-jerk) profile
//   targets    within ±25° of yaw and ±18° of pitch (the comfortable range inside a headset), a third of
//              them back near straight ahead, where people look most
//
// The gaze is not one of the rig's 57 shapes (the paper's rig has lids and brows, not eye direction): it is
// an input of the renderer beside the weights (renderer::Gaze), a curve of the performance, and recorded in
// datasets as eye/gaze.csv. Deterministic from the seed (synth/random.hpp).
#pragma once

#include "renderer/scene.hpp"

#include <cstdint>
#include <vector>

namespace vkface::synth {

// Fixation and saccade statistics (the limits tests check against).
inline constexpr double kMinFixationSeconds = 0.15;
inline constexpr double kMaxFixationSeconds = 2.5;
inline constexpr float kMaxGazeYawDegrees = 25, kMaxGazePitchDegrees = 18;
// The main sequence: a saccade of A degrees lasts kSaccadeBaseSeconds + A · kSaccadeSecondsPerDegree.
inline constexpr double kSaccadeBaseSeconds = 0.021, kSaccadeSecondsPerDegree = 0.0022;

// The gaze sampled at `rate` per second over [0, duration]: duration · rate + 1 samples. `tempo` as the
// identity's (> 1: shorter fixations).
std::vector<renderer::Gaze> gazeCurve(std::uint64_t seed, double duration, double tempo, double rate);

} // namespace vkface::synth
