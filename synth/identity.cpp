// Synthetic subjects and their sessions, drawn from seeds.
#include "synth/performance.hpp"
#include "synth/random.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <string_view>

namespace vkface::synth {

namespace {

constexpr std::uint32_t kHeldOutBase = 0x80000000u;

// Streams of one identity's seed: each part of a subject draws from its own.
enum Stream : std::uint64_t { kAppearance = 1, kVoice, kPersonality, kSession, kSlippage, kDrift, kLighting };

struct Accent {
    std::string_view voice;
    double share;
};

// The English voices of Debian's espeak-ng-data (espeak-ng --voices=en, the gmw ones; the mbrola ones need
// packages the project does not install). "en" is British English: the library knows it by that name, not
// by "en-gb".
constexpr std::array<Accent, 8> kAccents = {{{"en-us", 0.45},
                                             {"en", 0.15},
                                             {"en-gb-x-rp", 0.10},
                                             {"en-us-nyc", 0.10},
                                             {"en-gb-scotland", 0.05},
                                             {"en-029", 0.05},
                                             {"en-gb-x-gbclan", 0.05},
                                             {"en-gb-x-gbcwmd", 0.05}}};

constexpr std::array<std::string_view, 7> kMaleVariants = {"m1", "m2", "m3", "m4", "m5", "m6", "m7"};
constexpr std::array<std::string_view, 5> kFemaleVariants = {"f1", "f2", "f3", "f4", "f5"};

// The voice variants in Debian's espeak-ng-data 1.51 (espeak-ng --voices=variant): espeak-ng silently ignores
// a variant it does not have, so they are checked here.
constexpr std::array<std::string_view, 101> kVariants = {
    "Alex",       "Alicia",    "Andrea",    "Andy",       "Annie",     "AnxiousAndy", "Demonic",      "Denis",
    "Diogo",      "Gene",      "Gene2",     "Henrique",   "Hugo",      "Jacky",       "Lee",          "Marco",
    "Mario",      "Michael",   "Mike",      "Mr serious", "Nguyen",    "RicishayMax", "RicishayMax2", "RicishayMax3",
    "Storm",      "Tweaky",    "UniRobot",  "adam",       "anika",     "anikaRobot",  "announcer",    "antonio",
    "aunty",      "belinda",   "benjamin",  "boris",      "caleb",     "croak",       "david",        "ed",
    "edward",     "edward2",   "f1",        "f2",         "f3",        "f4",          "f5",           "fast",
    "grandma",    "grandpa",   "gustave",   "iven",       "iven2",     "iven3",       "iven4",        "john",
    "kaukovalta", "klatt",     "klatt2",    "klatt3",     "klatt4",    "klatt5",      "klatt6",       "linda",
    "m1",         "m2",        "m3",        "m4",         "m5",        "m6",          "m7",           "m8",
    "marcelo",    "max",       "michel",    "miguel",     "norbert",   "pablo",       "paul",         "pedro",
    "quincy",     "rob",       "robert",    "robosoft",   "robosoft2", "robosoft3",   "robosoft4",    "robosoft5",
    "robosoft6",  "robosoft7", "robosoft8", "sandro",     "shelby",    "steph",       "steph2",       "steph3",
    "travis",     "victor",    "whisper",   "whisperf",   "zac"};

std::uint32_t seed32(std::uint64_t seed) {
    return static_cast<std::uint32_t>(seed >> 32);
}

} // namespace

const char* splitName(Split split) {
    return split == Split::Training ? "training" : "held-out";
}

std::uint32_t identitySeed(Split split, std::uint32_t index) {
    VKFACE_CHECK(index < kHeldOutBase - 1);
    return split == Split::Training ? index + 1 : kHeldOutBase + index;
}

Split splitOfSeed(std::uint32_t seed) {
    return seed >= kHeldOutBase ? Split::HeldOut : Split::Training;
}

Result<void> validateVoice(const align::Voice& voice) {
    if (voice.wordsPerMinute < 80 || voice.wordsPerMinute > 450) {
        return makeError(fmt::format("voice '{}': {} words per minute is outside espeak-ng's range [80, 450]",
                                     voice.name, voice.wordsPerMinute));
    }
    if (voice.pitch < 0 || voice.pitch > 100) {
        return makeError(fmt::format("voice '{}': pitch {} is outside [0, 100]", voice.name, voice.pitch));
    }
    const std::size_t plus = voice.name.find('+');
    if (plus != std::string::npos) {
        const std::string_view variant = std::string_view(voice.name).substr(plus + 1);
        if (std::find(kVariants.begin(), kVariants.end(), variant) == kVariants.end()) {
            return makeError(fmt::format("espeak-ng has no voice variant '{}' in '{}' (list the variants with "
                                         "espeak-ng --voices=variant, e.g. en-us+f3)",
                                         variant, voice.name));
        }
    }
    return {};
}

Identity Identity::random(std::uint32_t seed) {
    Identity id;
    id.seed = seed;
    id.appearance = renderer::Appearance::random(seed32(derive(seed, {kAppearance})));

    Random voice(derive(seed, {kVoice}));
    double pick = voice.uniform();
    std::string_view accent = kAccents.back().voice;
    for (const Accent& a : kAccents) {
        if (pick < a.share) {
            accent = a.voice;
            break;
        }
        pick -= a.share;
    }
    const bool female = voice.chance(0.5);
    id.voice.name = std::string(accent);
    if (female) {
        id.voice.name += "+" + std::string(kFemaleVariants[voice.index(kFemaleVariants.size())]);
        id.voice.pitch = static_cast<int>(voice.uniform(45, 75));
    } else {
        // espeak-ng's default voice is male: a variant or none.
        const std::size_t v = voice.index(kMaleVariants.size() + 1);
        if (v < kMaleVariants.size()) {
            id.voice.name += "+" + std::string(kMaleVariants[v]);
        }
        id.voice.pitch = static_cast<int>(voice.uniform(30, 55));
    }
    id.voice.wordsPerMinute = static_cast<int>(voice.uniform(140, 201));

    Random person(derive(seed, {kPersonality}));
    id.tempo = person.uniform(0.85, 1.2);
    id.expressiveness = person.uniformf(0.6f, 1.3f);
    id.blinksPerMinute = person.uniformf(10.0f, 25.0f);
    id.slippageScale = person.uniformf(0.5f, 1.3f);
    return id;
}

SessionConditions Identity::conditions(std::uint32_t session) const {
    SessionConditions c;
    c.slippage = renderer::Slippage::random(seed32(derive(seed, {kSession, session, kSlippage})), slippageScale);
    c.slippageDrift =
        renderer::Slippage::random(seed32(derive(seed, {kSession, session, kDrift})), 0.3f * slippageScale);
    Random light(derive(seed, {kSession, session, kLighting}));
    // A quarter of sessions in a dark room, lit by the headset's LEDs alone.
    c.lighting.room = light.chance(0.25) ? light.uniformf(0.0f, 0.08f) : light.uniformf(0.25f, 1.0f);
    c.lighting.leds = light.uniformf(0.6f, 1.2f);
    c.noise = light.uniformf(0.004f, 0.03f);
    c.exposure = static_cast<float>(std::exp(light.uniform(std::log(0.75), std::log(1.35))));
    return c;
}

} // namespace vkface::synth
