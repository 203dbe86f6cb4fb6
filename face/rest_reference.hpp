// The wearer's rest reference, for a neutral network with config.rest (face/networks.hpp): per input scale, a
// running mean of the preprocessed mouth frames that the network itself called neutral. A new subject's rest
// differs from another's by about as much as a faint expression differs from rest, so a network that compares
// frame t with this wearer's rest separates the two where one on frame t alone cannot (models/README.md, "The
// neutral network").
//
// The rule, per frame t with preprocessed input x and the network's logit z (that the mouth is expressive),
// given the reference r it was computed with:
//   - a history's first frame (a session's start, a camera restarted) sets r = x before the network runs: the
//     wearer is taken to be at rest as the session starts;
//   - after the network, if z < -threshold (called neutral), r += rate * (x - r);
//   - if restartAfter > 0 and that many frames running moved nothing, the next frame starts r again, as a
//     first frame does (a session that started on an expression would otherwise never meet its rest).
// The live model runs it on the device (engine/ops/rest_reference.hpp); vkface eval and the tests on the host,
// with updateRestReference.
#pragma once

#include <cstdint>
#include <span>

namespace vkface::face {

struct RestReferenceOptions {
    float rate = 0.2f;                // how far a frame called neutral moves the reference toward it
    float threshold = 0.0f;           // called neutral: logit < -threshold
    std::uint32_t restartAfter = 150; // frames without a move that restart the reference (0: never); 5 s at 30 fps
};

// Tracks one reference's frames without a move, as the live model does.
struct RestReferenceState {
    std::uint32_t still = 0; // frames running that did not move the reference
    bool restart = true;     // the next frame sets the reference (a first frame, or restartAfter reached)
};

// Whether logit z calls the frame neutral under `options`.
inline bool calledNeutral(float logit, const RestReferenceOptions& options) {
    return logit < -options.threshold;
}

// The host's version of the rule (the definition the device's is tested against), one scale's preprocessed
// input at a time. Before the network, if state.restart: startRestReference for each scale, then
// state.restart = false and state.still = 0. After it: moveRestReference for each scale if the frame was
// called neutral, then advanceRestState once.
void startRestReference(std::span<float> reference, std::span<const float> frame);
void moveRestReference(std::span<float> reference, std::span<const float> frame, const RestReferenceOptions& options);
void advanceRestState(float logit, const RestReferenceOptions& options, RestReferenceState& state);

} // namespace vkface::face
