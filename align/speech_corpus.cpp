#include "align/speech_corpus.hpp"

#include "rig/rig.hpp"

#include <espeak-ng/speak_lib.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>

extern char** environ;

namespace vkface::align {

namespace {

std::mutex& espeakMutex() {
    static std::mutex mutex;
    return mutex;
}

struct Synthesis {
    std::vector<short> pcm;
    std::vector<Phoneme> phonemes;
};

// The synthesis in progress; set and cleared under espeakMutex(), read by espeak-ng's callback.
Synthesis* gSynthesis = nullptr;

int collect(short* wav, int samples, espeak_EVENT* events) {
    Synthesis* out = gSynthesis;
    if (out == nullptr) {
        return 0;
    }
    if (wav != nullptr && samples > 0) {
        out->pcm.insert(out->pcm.end(), wav, wav + samples);
    }
    for (espeak_EVENT* e = events; e->type != espeakEVENT_LIST_TERMINATED; ++e) {
        if (e->type == espeakEVENT_PHONEME) {
            char name[sizeof(e->id.string) + 1] = {};
            std::memcpy(name, e->id.string, sizeof(e->id.string));
            out->phonemes.push_back({name, e->audio_position / 1000.0});
        }
    }
    return 0;
}

// espeak-ng is initialized once per process and stays so; it reports its output rate.
Result<int> espeakRate() {
    static const int rate = [] {
        const int r = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                                        espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
        if (r > 0) {
            espeak_SetSynthCallback(collect);
        }
        return r;
    }();
    if (rate <= 0) {
        return makeError("espeak-ng failed to initialize: is its data installed (Debian package espeak-ng-data)?");
    }
    return rate;
}

Result<void> run(const std::vector<std::string>& args, const std::filesystem::path& log) {
    std::vector<char*> argv;
    for (const std::string& a : args) {
        argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int spawned = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
        return makeError(
            fmt::format("cannot run {}: {} (install it with scripts/setup.sh)", args[0], std::strerror(spawned)));
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            return makeError(fmt::format("waiting for {} failed: {}", args[0], std::strerror(errno)));
        }
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::ifstream in(log);
        std::stringstream text;
        text << in.rdbuf();
        return makeError(fmt::format("{} failed (status {}): {}", args[0], status, text.str()));
    }
    return {};
}

bool isPause(const Phoneme& p) {
    return p.name.empty() || p.name[0] == '_';
}

struct ShapeTarget {
    std::string_view shape;
    float weight;
};

struct PhonemeClass {
    std::vector<std::string_view> phonemes;
    std::vector<ShapeTarget> targets;
};

// Which shapes each of espeak-ng's English phonemes drives, and how far.
const std::vector<PhonemeClass>& phonemeClasses() {
    static const std::vector<PhonemeClass> classes = {
        {{"a", "aa", "a#", "A@", "aI", "aI3", "aU", "V", "O2", "O:", "O@", "OI", "0"},
         {{"jawOpen", 0.8f}, {"visemeAA", 1.0f}}},
        {{"i", "i:", "i@3", "eI", "j"}, {{"jawOpen", 0.25f}, {"visemeEE", 1.0f}, {"mouthStretchLeft", 0.4f}}},
        {{"I", "I#", "I2", "E", "e@", "@", "@2", "3", "3:"}, {{"jawOpen", 0.4f}, {"visemeIH", 1.0f}}},
        {{"u:", "U", "U@", "w"}, {{"jawOpen", 0.2f}, {"mouthPucker", 0.9f}}},
        {{"oU", "o@"}, {{"jawOpen", 0.5f}, {"visemeOH", 1.0f}, {"mouthPucker", 0.5f}}},
        {{"p", "b", "m"}, {{"mouthClose", 1.0f}, {"mouthPressLeft", 0.6f}}},
        {{"f", "v"}, {{"visemeFF", 1.0f}, {"mouthRollLower", 0.5f}}},
        {{"s", "z"}, {{"visemeSS", 1.0f}, {"jawOpen", 0.1f}}},
        {{"S", "Z", "tS", "dZ"}, {{"visemeCH", 1.0f}, {"mouthFunnel", 0.6f}}},
        {{"T", "D"}, {{"tongueOut", 0.8f}, {"jawOpen", 0.2f}}},
        {{"t", "d", "n", "l", "n-", "t#"}, {{"tongueUp", 0.9f}, {"jawOpen", 0.2f}}},
        {{"r", "r-"}, {{"tongueCurlUp", 0.8f}, {"mouthPucker", 0.3f}}},
        {{"k", "g", "N", "h", "?"}, {{"jawOpen", 0.3f}}},
    };
    return classes;
}

} // namespace

Result<SpokenSentence> speak(std::string_view text, const Voice& voice) {
    std::lock_guard lock(espeakMutex());
    VKFACE_ASSIGN(const int rate, espeakRate());
    if (espeak_SetVoiceByName(voice.name.c_str()) != EE_OK) {
        return makeError(fmt::format("espeak-ng has no voice '{}' (list them with espeak-ng --voices)", voice.name));
    }
    espeak_SetParameter(espeakRATE, voice.wordsPerMinute, 0);
    espeak_SetParameter(espeakPITCH, voice.pitch, 0);
    Synthesis synthesis;
    const std::string utf8(text);
    gSynthesis = &synthesis;
    const bool spoken =
        espeak_Synth(utf8.c_str(), utf8.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, nullptr) == EE_OK &&
        espeak_Synchronize() == EE_OK;
    gSynthesis = nullptr;
    if (!spoken) {
        return makeError(fmt::format("espeak-ng could not speak \"{}\"", text));
    }
    SpokenSentence s;
    s.audio.sampleRate = rate;
    s.audio.samples.resize(synthesis.pcm.size());
    std::transform(synthesis.pcm.begin(), synthesis.pcm.end(), s.audio.samples.begin(),
                   [](short v) { return static_cast<float>(v) / 32768.0f; });
    s.phonemes = std::move(synthesis.phonemes);
    return s;
}

Result<std::vector<std::string>> readLines(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot read {}: {}", path.string(), std::strerror(errno)));
    }
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) {
            line.pop_back();
        }
        if (!line.empty()) {
            lines.push_back(std::move(line));
        }
    }
    return lines;
}

Result<TempoChange> changeTempo(const Audio& audio, std::span<const double> factors,
                                const std::filesystem::path& workDir) {
    if (factors.empty() || audio.samples.size() < factors.size()) {
        return makeError("a tempo change needs at least one factor and one sample per segment");
    }
    const std::filesystem::path original = workDir / "tempo_original.wav";
    VKFACE_TRY(writeWav(original, audio.samples, wavFormat(audio)));
    std::vector<double> warpedKnots{0.0}, originalKnots{0.0};
    TempoChange change;
    change.audio.sampleRate = audio.sampleRate;
    const std::size_t n = audio.samples.size();
    for (std::size_t k = 0; k < factors.size(); ++k) {
        if (!(factors[k] >= 0.1 && factors[k] <= 10)) {
            return makeError(fmt::format("tempo factor {} is outside sox's useful range [0.1, 10]", factors[k]));
        }
        const std::size_t begin = k * n / factors.size();
        const std::size_t end = (k + 1) * n / factors.size();
        const std::filesystem::path part = workDir / fmt::format("tempo_part{}.wav", k);
        VKFACE_TRY(run({"sox", "-D", original.string(), part.string(), "trim", fmt::format("{}s", begin),
                        fmt::format("{}s", end - begin), "tempo", "-s", fmt::format("{}", factors[k])},
                       workDir / "sox.log"));
        VKFACE_ASSIGN(Audio piece, readAudio(part));
        change.audio.samples.insert(change.audio.samples.end(), piece.samples.begin(), piece.samples.end());
        warpedKnots.push_back(static_cast<double>(change.audio.samples.size()) / audio.sampleRate);
        originalKnots.push_back(static_cast<double>(end) / audio.sampleRate);
    }
    VKFACE_ASSIGN(change.warpedToOriginal, TimeMap::fromKnots(warpedKnots, originalKnots));
    VKFACE_ASSIGN(change.originalToWarped, TimeMap::fromKnots(originalKnots, warpedKnots));
    return change;
}

TruePoints phonemeTruth(const SpokenSentence& reference, const SpokenSentence& subject, const TimeMap* subjectWarp) {
    std::vector<const Phoneme*> a, b;
    for (const Phoneme& p : reference.phonemes) {
        if (!isPause(p)) {
            a.push_back(&p);
        }
    }
    for (const Phoneme& p : subject.phonemes) {
        if (!isPause(p)) {
            b.push_back(&p);
        }
    }
    // Longest common subsequence of the names: the sounds both voices make, in order.
    std::vector<std::vector<std::uint16_t>> lcs(a.size() + 1, std::vector<std::uint16_t>(b.size() + 1, 0));
    for (std::size_t i = a.size(); i-- > 0;) {
        for (std::size_t j = b.size(); j-- > 0;) {
            lcs[i][j] = a[i]->name == b[j]->name ? static_cast<std::uint16_t>(lcs[i + 1][j + 1] + 1)
                                                 : std::max(lcs[i + 1][j], lcs[i][j + 1]);
        }
    }
    TruePoints t;
    for (std::size_t i = 0, j = 0; i < a.size() && j < b.size();) {
        if (a[i]->name == b[j]->name) {
            t.reference.push_back(a[i]->onset);
            t.subject.push_back(subjectWarp ? (*subjectWarp)(b[j]->onset) : b[j]->onset);
            ++i;
            ++j;
        } else if (lcs[i + 1][j] >= lcs[i][j + 1]) {
            ++i;
        } else {
            ++j;
        }
    }
    return t;
}

LabelTable phonemeLabels(const SpokenSentence& sentence, double fps) {
    VKFACE_CHECK(fps > 0);
    LabelTable labels;
    std::vector<bool> used(rig::kShapeCount, false);
    for (const PhonemeClass& c : phonemeClasses()) {
        for (const ShapeTarget& t : c.targets) {
            const std::optional<std::size_t> index = rig::indexOf(t.shape);
            VKFACE_CHECK(index.has_value());
            used[*index] = true;
        }
    }
    std::vector<std::size_t> column(rig::kShapeCount, 0); // rig index → label column
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        if (used[i]) {
            column[i] = labels.shapes.size();
            labels.shapes.push_back(i);
        }
    }

    // Piecewise-constant targets on a 1 ms grid, then a moving average over 41 ms for coarticulation.
    const double duration = sentence.audio.duration();
    const auto steps = static_cast<std::size_t>(std::ceil(duration * 1000)) + 1;
    const std::size_t columns = labels.shapes.size();
    std::vector<float> target(steps * columns, 0.0f);
    std::vector<float> sounding(steps, 0.0f);
    const std::vector<Phoneme>& ph = sentence.phonemes;
    for (std::size_t p = 0; p < ph.size(); ++p) {
        if (isPause(ph[p])) {
            continue;
        }
        const double end = p + 1 < ph.size() ? ph[p + 1].onset : duration;
        const auto from = static_cast<std::size_t>(std::lround(ph[p].onset * 1000));
        const auto to = std::min(steps, static_cast<std::size_t>(std::lround(end * 1000)));
        for (const PhonemeClass& c : phonemeClasses()) {
            if (std::find(c.phonemes.begin(), c.phonemes.end(), ph[p].name) == c.phonemes.end()) {
                continue;
            }
            for (const ShapeTarget& t : c.targets) {
                const std::size_t col = column[*rig::indexOf(t.shape)];
                for (std::size_t k = from; k < to; ++k) {
                    target[k * columns + col] = t.weight;
                }
            }
        }
        for (std::size_t k = from; k < to; ++k) {
            sounding[k] = 1.0f;
        }
    }
    constexpr std::ptrdiff_t kHalf = 20;
    const auto smooth = [&](std::size_t k, std::size_t col, std::size_t stride, const std::vector<float>& v) {
        double sum = 0;
        for (std::ptrdiff_t d = -kHalf; d <= kHalf; ++d) {
            const auto at = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(k) + d, 0,
                                                       static_cast<std::ptrdiff_t>(steps) - 1);
            sum += v[static_cast<std::size_t>(at) * stride + col];
        }
        return static_cast<float>(sum / (2 * kHalf + 1));
    };
    const auto frames = static_cast<std::size_t>(std::ceil(duration * fps - 1e-6));
    for (std::size_t f = 0; f < frames; ++f) {
        const double t = static_cast<double>(f) / fps;
        const std::size_t k = std::min(steps - 1, static_cast<std::size_t>(std::lround(t * 1000)));
        labels.frames.push_back(static_cast<long>(f));
        labels.times.push_back(t);
        for (std::size_t col = 0; col < columns; ++col) {
            labels.weights.push_back(std::clamp(smooth(k, col, columns, target), 0.0f, 1.0f));
        }
        labels.neutral.push_back(smooth(k, 0, 1, sounding) < 0.5f ? 1.0f : 0.0f);
    }
    return labels;
}

std::vector<double> absoluteErrors(const TimeMap& subjectToReference, const TruePoints& truth) {
    std::vector<double> errors(truth.subject.size());
    for (std::size_t k = 0; k < errors.size(); ++k) {
        errors[k] = std::abs(subjectToReference(truth.subject[k]) - truth.reference[k]);
    }
    return errors;
}

ErrorStats errorStats(std::vector<double> errors) {
    ErrorStats s;
    s.count = errors.size();
    if (errors.empty()) {
        return s;
    }
    std::sort(errors.begin(), errors.end());
    const auto at = [&](double q) {
        const double pos = q * static_cast<double>(errors.size() - 1);
        const auto lo = static_cast<std::size_t>(std::floor(pos));
        const std::size_t hi = std::min(errors.size() - 1, lo + 1);
        return errors[lo] + (pos - static_cast<double>(lo)) * (errors[hi] - errors[lo]);
    };
    s.median = at(0.5);
    s.p95 = at(0.95);
    s.max = errors.back();
    return s;
}

ErrorStats mapError(const TimeMap& subjectToReference, const TruePoints& truth) {
    return errorStats(absoluteErrors(subjectToReference, truth));
}

} // namespace vkface::align
