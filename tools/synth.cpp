// vkface synth: the synthetic HMD user. Writes a training dataset of N identities (training or held-out
// seeds), or one subject's performance as a recorded session with its true labels and voice, for the
// paper's data path: a reference session's labels carried to a subject's by `vkface align`, then
// `vkface dataset from-session`.
#include "tools/commands.hpp"
#include "tools/lib/shared_data.hpp"

#include "align/audio.hpp"
#include "align/speech_corpus.hpp"
#include "core/audio_file.hpp"
#include "synth/dataset.hpp"
#include "synth/session.hpp"
#include "synth/take.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace vkface::tools {

namespace {

namespace fs = std::filesystem;
using namespace vkface::synth;

struct SynthOptions {
    std::string output;
    std::string session;
    std::uint32_t identities = 1;
    std::uint32_t first = 0; // the first identity's index within its split
    bool heldOut = false;
    std::uint32_t sessions = 1; // per identity
    std::uint32_t sentences = 10;
    std::uint32_t scriptSeed = 1;
    int repetitions = 2;
    std::string sentenceFile = sharedData("data/harvard-sentences.txt").string();
    std::string cameras = "mouth,eye";
    std::uint64_t frames = 0;   // at most this many mouth frames in all (0: the whole performances)
    double seconds = 0;         // at most this long of each performance (0: the whole)
    bool sentencesOnly = false; // the sentences alone, in order, instead of the paper's protocol
    bool force = false;
    bool quiet = false;
};

// frames, frames/s and the time left, redrawn in place on a terminal; silent elsewhere.
class ProgressBar {
public:
    ProgressBar(std::uint64_t total, bool enabled)
        : total_(total)
        , enabled_(enabled && isatty(fileno(stderr)) != 0)
        , start_(Clock::now()) {}

    void update(std::uint64_t done, bool last = false) {
        if (!enabled_) {
            return;
        }
        const auto now = Clock::now();
        if (!last && now - drawn_ < std::chrono::milliseconds(200)) {
            return;
        }
        drawn_ = now;
        const double seconds = std::chrono::duration<double>(now - start_).count();
        const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0;
        const double left = rate > 0 ? static_cast<double>(total_ - std::min(done, total_)) / rate : 0;
        const int filled = total_ ? static_cast<int>(30 * std::min(done, total_) / total_) : 30;
        fmt::print(stderr, "\r[{:=<{}}{:<{}}] {}/{} frames  {:.1f} frames/s  ETA {}:{:02}  ", "", filled, "",
                   30 - filled, done, total_, rate, static_cast<int>(left) / 60, static_cast<int>(left) % 60);
        if (last) {
            fmt::print(stderr, "\n");
        }
    }

private:
    using Clock = std::chrono::steady_clock;
    std::uint64_t total_;
    bool enabled_;
    Clock::time_point start_, drawn_{};
};

Result<std::vector<std::string>> sentences(const SynthOptions& o) {
    VKFACE_ASSIGN(std::vector<std::string> all, align::readLines(o.sentenceFile));
    if (all.size() < o.sentences) {
        return makeError(
            fmt::format("{} has {} sentences; --sentences asks for {}", o.sentenceFile, all.size(), o.sentences));
    }
    all.resize(o.sentences);
    return all;
}

Result<Performance> performAs(const Identity& identity, const SynthOptions& o, std::uint32_t scriptSeed) {
    VKFACE_ASSIGN(const std::vector<std::string> spoken, sentences(o));
    Script script;
    if (o.sentencesOnly) {
        for (const std::string& sentence : spoken) {
            script.items.push_back({.kind = SegmentKind::Sentence, .text = sentence});
        }
    } else {
        script = Script::protocol(spoken, scriptSeed, o.repetitions);
    }
    Result<Performance> performance = perform(identity, script);
    if (!performance) {
        return std::move(performance).error().context(fmt::format("performing identity {}", identity.seed));
    }
    return performance;
}

Result<void> writeDataset(const SynthOptions& o, const GlobalOptions& global) {
    DatasetOptions options;
    options.mouth = o.cameras.find("mouth") != std::string::npos;
    options.eye = o.cameras.find("eye") != std::string::npos;
    options.force = o.force;
    const Split split = o.heldOut ? Split::HeldOut : Split::Training;
    nlohmann::json seeds = nlohmann::json::array();
    for (std::uint32_t i = 0; i < o.identities; ++i) {
        seeds.push_back(identitySeed(split, o.first + i));
    }
    options.description = {{"command", "vkface synth"},
                           {"split", splitName(split)},
                           {"identitySeeds", seeds},
                           {"sessionsPerIdentity", o.sessions},
                           {"sentences", o.sentences},
                           {"sentenceFile", fs::path(o.sentenceFile).filename().string()},
                           {"scriptSeed", o.scriptSeed},
                           {"repetitions", o.repetitions},
                           {"frameLimit", o.frames},
                           {"secondsPerPerformance", o.seconds},
                           {"scriptSeedAddsIdentity", true},
                           {"sentencesOnly", o.sentencesOnly},
                           {"margin", "rendered (the camera's field widened by the stored margin)"}};

    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    // A refusal comes at once, not after the performances (the writer checks again when it creates it).
    if (std::error_code ec; fs::exists(o.output, ec) && !o.force) {
        return makeError(
            fmt::format("{} exists already: choose another output folder, or give --force to replace it", o.output));
    }
    // Performances first: their lengths give the progress bar its total.
    std::vector<std::pair<Performance, std::uint32_t>> takes; // with the session
    std::uint64_t total = 0;
    for (std::uint32_t i = 0; i < o.identities; ++i) {
        const Identity identity = Identity::random(identitySeed(split, o.first + i));
        for (std::uint32_t s = 0; s < o.sessions; ++s) {
            // Each subject's script in an order of its own.
            VKFACE_ASSIGN(Performance performance, performAs(identity, o, o.scriptSeed + identity.seed + s));
            takes.emplace_back(std::move(performance), s);
        }
    }
    std::uint64_t mouthLeft = o.frames ? o.frames : ~std::uint64_t{0};
    std::vector<double> durations;
    for (const auto& [performance, session] : takes) {
        double d = o.seconds > 0 ? std::min(o.seconds, performance.duration) : performance.duration;
        const std::uint64_t mouth = framesOver(Camera::Mouth, d);
        if (mouth > mouthLeft) {
            d = static_cast<double>(mouthLeft) / kMouthFps;
        }
        mouthLeft -= std::min(mouthLeft, framesOver(Camera::Mouth, d));
        durations.push_back(d);
        total += (options.mouth ? framesOver(Camera::Mouth, d) : 0) + (options.eye ? framesOver(Camera::Eye, d) : 0);
    }

    VKFACE_ASSIGN(std::unique_ptr<DatasetWriter> writer, DatasetWriter::create(o.output, options));
    ProgressBar bar(total, !o.quiet);
    std::uint64_t done = 0;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < takes.size(); ++k) {
        if (durations[k] <= 0) {
            continue;
        }
        const Performance& performance = takes[k].first;
        const std::uint32_t session = takes[k].second;
        const SessionConditions conditions = performance.identity.conditions(session);
        Take take = takeOf(performance, conditions, session);
        take.duration = durations[k];
        VKFACE_ASSIGN(
            std::unique_ptr<SyntheticHeadset> headset,
            SyntheticHeadset::create(*device, performance.identity, conditions, storedHeadsetOptions(session)));
        const std::uint64_t before = done;
        VKFACE_TRY(writeTake(*writer, *headset, take, [&](std::uint64_t n) { bar.update(done = before + n); }));
    }
    VKFACE_TRY(writer->finish());
    bar.update(done, true);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print("wrote {}: {} mouth and {} eye frames of {} identities in {:.1f} s ({:.1f} frames/s) on {}\n", o.output,
               writer->frames(Camera::Mouth), writer->frames(Camera::Eye), o.identities, seconds,
               static_cast<double>(done) / seconds, device->describe());
    return {};
}

// One subject's performance as a session folder, with its true labels (truth.csv, 30 fps, from the start of
// its audio) and its voice (voice.wav) inside it: the reference's truth is what `vkface align` carries.
Result<void> writeSubjectSession(const SynthOptions& o, const GlobalOptions& global) {
    const Split split = o.heldOut ? Split::HeldOut : Split::Training;
    const Identity identity = Identity::random(identitySeed(split, o.first));
    // Every session subject gets the same script order, so a subject speaks the reference's sentences in
    // the reference's order (what alignment to a reference needs).
    VKFACE_ASSIGN(const Performance performance, performAs(identity, o, o.scriptSeed));
    std::error_code ec;
    if (fs::exists(o.session, ec) && !o.force) {
        return makeError(
            fmt::format("{} exists already: choose another folder, or give --force to replace it", o.session));
    }
    // Written beside its place and moved there whole: an interrupted run leaves no session without its labels
    // (an existing one given --force stays until the new one is complete).
    const fs::path finished = o.session;
    const fs::path folder = finished.string() + ".partial";
    fs::remove_all(folder, ec);
    struct RemoveUnlessDone {
        const fs::path& path;
        bool done = false;
        ~RemoveUnlessDone() {
            if (!done) {
                std::error_code ignored;
                fs::remove_all(path, ignored);
            }
        }
    } cleanup{folder};
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    const SessionConditions conditions = identity.conditions(0);
    Take take = takeOf(performance, conditions, 0);
    align::Audio audio = performance.audio;
    if (o.seconds > 0 && o.seconds < take.duration) {
        take.duration = o.seconds;
        audio.samples.resize(
            std::min(audio.samples.size(), static_cast<std::size_t>(std::ceil(o.seconds * audio.sampleRate))));
    }
    VKFACE_TRY(writeSession(*device, folder, identity, conditions, take, audio));
    rig::LabelTable truth = rig::LabelTable::wholeRig();
    for (std::uint64_t k = 0; k < framesOver(Camera::Mouth, take.duration); ++k) {
        const double t = static_cast<double>(k) / kMouthFps;
        const Moment m = take.at(t);
        truth.append(static_cast<long>(k), t, m.weights, m.neutral);
    }
    VKFACE_TRY(rig::writeLabels(folder / "truth.csv", truth));
    VKFACE_TRY(writeWav(folder / "voice.wav", audio.samples, align::wavFormat(audio)));
    fs::remove_all(finished, ec);
    fs::rename(folder, finished, ec);
    if (ec) {
        return makeError(fmt::format("could not move the finished session {} to {}: {}", folder.string(),
                                     finished.string(), ec.message()));
    }
    cleanup.done = true;
    fmt::print("wrote the session {} of identity {} ({}): {:.1f} s, {} frames of labels in truth.csv, its voice in "
               "voice.wav\n",
               o.session, identity.seed, splitName(split), take.duration, truth.rows());
    return {};
}

void setupSynth(CLI::App& cmd, GlobalOptions& global) {
    static SynthOptions o;
    cmd.description("Write a synthetic training dataset (-o DIR), or one synthetic subject's session (--session "
                    "DIR) in the recording format with its true labels and voice");
    cmd.add_option("-o,--out,--output", o.output, "The dataset folder to write");
    cmd.add_option("--session", o.session, "Write a session folder of identity --first instead of a dataset");
    cmd.add_option("--identities", o.identities, "Identities in the dataset")->capture_default_str();
    cmd.add_option("--first", o.first, "Index of the first identity within its split")->capture_default_str();
    cmd.add_flag("--held-out", o.heldOut, "Identities from the held-out seeds (disjoint from training's)");
    cmd.add_option("--sessions", o.sessions, "Sessions (conditions) per identity")->capture_default_str();
    cmd.add_option("--sentences", o.sentences, "Harvard sentences each subject speaks")->capture_default_str();
    cmd.add_option("--sentence-file", o.sentenceFile, "The sentences, one a line")->capture_default_str();
    cmd.add_option("--script-seed", o.scriptSeed,
                   "Order of the scripts: each dataset subject adds its seed to it; sessions use it as is, so every "
                   "session subject speaks in the same order")
        ->capture_default_str();
    cmd.add_option("--repetitions", o.repetitions, "Times each expression is held")->capture_default_str();
    cmd.add_option("--cameras", o.cameras, "mouth, eye or mouth,eye")->capture_default_str();
    cmd.add_option("--frames", o.frames, "At most this many mouth frames in all (0: every performance whole)");
    cmd.add_flag("--sentences-only", o.sentencesOnly,
                 "Speak the sentences in order and nothing else (the paper's protocol otherwise)");
    cmd.add_option("--seconds", o.seconds, "At most this long of each performance (0: the whole)");
    cmd.add_flag("--force", o.force, "Replace the output folder if it exists");
    cmd.add_flag("--quiet", o.quiet, "No progress bar");
    cmd.callback([&global] {
        Result<void> r = makeError("give --output DIR (a dataset) or --session DIR (a session)");
        if (!o.session.empty() && o.output.empty()) {
            r = writeSubjectSession(o, global);
        } else if (!o.output.empty() && o.session.empty()) {
            r = writeDataset(o, global);
        }
        if (!r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(synth, setupSynth);

} // namespace vkface::tools
