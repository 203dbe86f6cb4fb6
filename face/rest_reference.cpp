#include "face/rest_reference.hpp"

#include <algorithm>

namespace vkface::face {

void startRestReference(std::span<float> reference, std::span<const float> frame) {
    std::copy(frame.begin(), frame.end(), reference.begin());
}

void moveRestReference(std::span<float> reference, std::span<const float> frame, const RestReferenceOptions& options) {
    for (std::size_t i = 0; i < reference.size(); ++i) {
        reference[i] += options.rate * (frame[i] - reference[i]);
    }
}

void advanceRestState(float logit, const RestReferenceOptions& options, RestReferenceState& state) {
    state.restart = false;
    if (calledNeutral(logit, options)) {
        state.still = 0;
        return;
    }
    ++state.still;
    if (options.restartAfter > 0 && state.still >= options.restartAfter) {
        state.restart = true;
        state.still = 0;
    }
}

} // namespace vkface::face
