#include "synth/take.hpp"

namespace vkface::synth {

namespace {

nlohmann::json vec(const glm::vec3& v) {
    return {v.x, v.y, v.z};
}

} // namespace

nlohmann::json describe(const Identity& identity) {
    const renderer::Appearance& a = identity.appearance;
    return {{"seed", identity.seed},
            {"split", splitName(splitOfSeed(identity.seed))},
            {"voice",
             {{"name", identity.voice.name}, {"wpm", identity.voice.wordsPerMinute}, {"pitch", identity.voice.pitch}}},
            {"tempo", identity.tempo},
            {"expressiveness", identity.expressiveness},
            {"blinksPerMinute", identity.blinksPerMinute},
            {"slippageScale", identity.slippageScale},
            {"appearance",
             {{"skinTone", a.skinTone},
              {"facialHair", a.facialHair},
              {"lipColor", vec(a.lipColor)},
              {"hairColor", vec(a.hairColor)},
              {"irisColor", vec(a.irisColor)},
              {"proportions",
               {a.faceWidth, a.faceLength, a.jawWidth, a.noseLength, a.noseWidth, a.mouthWidth, a.lipFullness,
                a.eyeSpacing}}}}};
}

nlohmann::json describe(const SessionConditions& c) {
    return {{"slippage", {{"rotation", vec(c.slippage.rotation)}, {"translation", vec(c.slippage.translation)}}},
            {"slippageDrift",
             {{"rotation", vec(c.slippageDrift.rotation)}, {"translation", vec(c.slippageDrift.translation)}}},
            {"room", c.lighting.room},
            {"leds", c.lighting.leds},
            {"noise", c.noise},
            {"exposure", c.exposure}};
}

Take takeOf(const Performance& performance, const SessionConditions& conditions, std::uint32_t session) {
    Take take;
    take.identitySeed = performance.identity.seed;
    take.split = splitOfSeed(performance.identity.seed);
    take.session = session;
    take.duration = performance.duration;
    take.at = [&performance](double t) {
        Moment m;
        m.weights = performance.weightsAt(t);
        m.neutral = performance.neutralAt(t);
        m.head = performance.headAt(t);
        m.gaze = performance.gazeAt(t);
        return m;
    };
    nlohmann::json segments = nlohmann::json::array();
    for (const Segment& s : performance.segments) {
        segments.push_back({{"kind", segmentKindName(s.kind)}, {"label", s.label}, {"start", s.start}, {"end", s.end}});
    }
    take.about = {
        {"identity", describe(performance.identity)}, {"conditions", describe(conditions)}, {"segments", segments}};
    return take;
}

} // namespace vkface::synth
