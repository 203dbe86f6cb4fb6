// Small hand-made takes for the synthetic user's tests: a subject opening the jaw, smiling and blinking,
// with a slight head turn and the eyes looking from side to side, over a fraction of a second (a few dozen
// frames).
#pragma once

#include "rig/rig.hpp"
#include "synth/dataset.hpp"
#include "tests/support/device_fixture.hpp"

#include <glm/gtc/quaternion.hpp>

#include <cmath>

namespace vkface::synth::testing {

inline Identity testIdentity(std::uint32_t seed) {
    Identity identity;
    identity.seed = seed;
    identity.appearance = renderer::Appearance::random(seed);
    return identity;
}

inline SessionConditions testConditions() {
    SessionConditions c;
    c.slippage = renderer::Slippage::random(7, 0.5f);
    c.slippageDrift = renderer::Slippage::random(8, 0.5f);
    c.lighting = {0.6f, 1.0f};
    c.noise = 0.02f;
    c.exposure = 1.1f;
    return c;
}

inline Moment testMoment(double t) {
    Moment m;
    const float open = static_cast<float>(0.5 - 0.5 * std::cos(2 * M_PI * t / 0.6));
    m.weights[*rig::indexOf("jawOpen")] = open;
    m.weights[*rig::indexOf("mouthSmileLeft")] = 1.0f - open;
    m.weights[*rig::indexOf("eyeBlinkLeft")] = open > 0.8f ? 1.0f : 0.0f;
    m.neutral = open < 0.05f ? 1.0f : 0.0f;
    m.head = glm::angleAxis(static_cast<float>(0.05 * t), glm::vec3(0.0f, 1.0f, 0.0f));
    m.gaze = {static_cast<float>(0.4 * std::sin(2 * M_PI * t / 0.4)), -0.1f};
    return m;
}

inline Take testTake(std::uint32_t seed, Split split, double seconds) {
    Take take;
    take.identitySeed = seed;
    take.split = split;
    take.duration = seconds;
    take.at = testMoment;
    take.about = {{"script", "jaw, smile and blink test"}};
    return take;
}

// Writes a dataset of the given takes into `folder`.
inline Result<void> writeTestDataset(DeviceContext& device, const std::filesystem::path& folder,
                                     const std::vector<Take>& takes, DatasetOptions options = {}) {
    options.description = {{"test", true}};
    VKFACE_ASSIGN(std::unique_ptr<DatasetWriter> writer, DatasetWriter::create(folder, options));
    for (const Take& take : takes) {
        VKFACE_ASSIGN(std::unique_ptr<SyntheticHeadset> headset,
                      SyntheticHeadset::create(device, testIdentity(take.identitySeed), testConditions(),
                                               storedHeadsetOptions(take.session)));
        VKFACE_TRY(writeTake(*writer, *headset, take));
    }
    return writer->finish();
}

} // namespace vkface::synth::testing
