// The headset's cameras looking at a synthetic subject: a performance's mouth and eye frames rendered as the
// cameras see them (the subject's appearance, the session's slippage drifting over time, its lighting,
// exposure and sensor noise), on the application's device. Used by the dataset writer, by sessions in the
// recording format, and by `vkface run`'s embedded default.
//
// Deterministic: the same identity, conditions, performance, time and frame index give the same bytes.
// One thread at a time.
#pragma once

#include "engine/device.hpp"
#include "renderer/image_io.hpp"
#include "synth/performance.hpp"

#include <cstdint>
#include <memory>

namespace vkface::synth {

struct HeadsetOptions {
    // The size each camera is rendered at: the cameras' own (640x480 RGB, 320x240 IR) by default; smaller
    // for datasets, which store only what the networks' preprocessing needs plus a margin.
    std::uint32_t mouthWidth = 640;
    std::uint32_t mouthHeight = 480;
    std::uint32_t eyeWidth = 320;
    std::uint32_t eyeHeight = 240;
    renderer::EyeSide eye = renderer::EyeSide::Left; // the eye the eye camera watches
};

class SyntheticHeadset {
public:
    static Result<std::unique_ptr<SyntheticHeadset>> create(DeviceContext& device, const Identity& identity,
                                                            const SessionConditions& conditions,
                                                            const HeadsetOptions& options = {});
    virtual ~SyntheticHeadset() = default;

    // The mouth camera's frame (RGB) and the eye camera's (gray) at time `t` of `performance`. `frameIndex`
    // seeds the sensor noise of that camera's frame.
    virtual Result<renderer::Image> mouthFrame(const Performance& performance, double t, std::uint64_t frameIndex) = 0;
    virtual Result<renderer::Image> eyeFrame(const Performance& performance, double t, std::uint64_t frameIndex) = 0;
};

} // namespace vkface::synth
