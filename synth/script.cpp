// Scripts: what a synthetic subject is asked to do, after the paper's recording protocol (Section 4).
#include "synth/expressions.hpp"
#include "synth/performance.hpp"
#include "synth/random.hpp"

namespace vkface::synth {

namespace {

constexpr std::uint64_t kShuffleStream = 11;
constexpr std::uint64_t kOverlayStream = 12;
constexpr std::uint64_t kPairingStream = 13;
// The share of sentences spoken with an expression held (smiling while talking, brows raised, ...).
constexpr double kOverlayShare = 0.3;
// Explicit neutral holds in a protocol, besides the gaps between items.
constexpr int kNeutralHolds = 2;
constexpr double kNeutralHoldSeconds = 2.0;

} // namespace

const char* segmentKindName(SegmentKind kind) {
    switch (kind) {
    case SegmentKind::Neutral:
        return "neutral";
    case SegmentKind::Sentence:
        return "sentence";
    case SegmentKind::Expression:
        return "expression";
    case SegmentKind::EyeExpression:
        return "eye-expression";
    }
    return "?";
}

Script Script::protocol(const std::vector<std::string>& sentences, std::uint32_t seed, int repetitions) {
    VKFACE_CHECK(repetitions >= 0);
    Script script;
    for (const std::string& s : sentences) {
        script.items.push_back({.kind = SegmentKind::Sentence, .text = s, .seconds = 0, .overlay = {}});
    }
    std::vector<std::string_view> eye;
    for (int r = 0; r < repetitions; ++r) {
        for (const Expression& e : expressions()) {
            if (e.region == ExpressionRegion::Eye) {
                eye.push_back(e.name);
            } else {
                script.items.push_back(
                    {.kind = SegmentKind::Expression, .text = std::string(e.name), .seconds = 0, .overlay = {}});
            }
        }
    }
    for (int k = 0; k < kNeutralHolds; ++k) {
        script.items.push_back(
            {.kind = SegmentKind::Neutral, .text = {}, .seconds = kNeutralHoldSeconds, .overlay = {}});
    }
    Random shuffle(derive(seed, {kShuffleStream}));
    for (std::size_t k = script.items.size(); k > 1; --k) {
        std::swap(script.items[k - 1], script.items[shuffle.index(k)]);
    }
    // Eye-region expressions ride on mouth expressions, each on its own; any left over are held alone.
    std::vector<std::size_t> hosts;
    for (std::size_t k = 0; k < script.items.size(); ++k) {
        if (script.items[k].kind == SegmentKind::Expression) {
            hosts.push_back(k);
        }
    }
    Random pairing(derive(seed, {kPairingStream}));
    for (std::size_t k = hosts.size(); k > 1; --k) {
        std::swap(hosts[k - 1], hosts[pairing.index(k)]);
    }
    for (std::size_t k = 0; k < eye.size(); ++k) {
        if (k < hosts.size()) {
            script.items[hosts[k]].overlay = std::string(eye[k]);
        } else {
            script.items.push_back(
                {.kind = SegmentKind::EyeExpression, .text = std::string(eye[k]), .seconds = 0, .overlay = {}});
        }
    }
    std::vector<std::string_view> overlays;
    for (const Expression& e : expressions()) {
        if (e.withSpeech) {
            overlays.push_back(e.name);
        }
    }
    Random overlay(derive(seed, {kOverlayStream}));
    for (ScriptItem& item : script.items) {
        if (item.kind == SegmentKind::Sentence && overlay.chance(kOverlayShare)) {
            item.overlay = std::string(overlays[overlay.index(overlays.size())]);
        }
    }
    return script;
}

} // namespace vkface::synth
