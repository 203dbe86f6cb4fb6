// vkface synth-transfer: the paper's label transfer measured where the truth is known (synth/transfer_study.hpp).
// A reference subject (a training identity) and held-out subjects each speak the same Harvard sentences in
// their own voice and rate; the reference's true weights at 30 fps are carried to each subject as `vkface
// align` carries them and compared with the subject's own: the mean absolute error per frame over the 29
// speech shapes, within the subject's speech, as a table per subject.
//
//   vkface synth-transfer --subjects 10 --sentences 10
#include "align/aligner.hpp"
#include "align/speech_corpus.hpp"
#include "synth/performance.hpp"
#include "synth/transfer_study.hpp"
#include "tools/commands.hpp"
#include "tools/lib/shared_data.hpp"

#include <fmt/format.h>

#include <string>
#include <vector>

namespace vkface::tools {

namespace {

struct TransferArguments {
    std::uint32_t subjects = 10;
    std::uint32_t sentences = 10;
    std::uint32_t firstSentence = 0;
    std::uint32_t reference = 0; // training identity index
    std::string sentencesFile = sharedData("data/harvard-sentences.txt").string();
};

constexpr double kFps = 30;

struct Stats {
    double median = 0, p95 = 0, mean = 0;
    std::size_t count = 0;
};

Stats statsOf(const std::vector<double>& v) {
    Stats s;
    const align::ErrorStats e = align::errorStats(v);
    s.median = e.median;
    s.p95 = e.p95;
    s.count = e.count;
    for (double x : v) {
        s.mean += x;
    }
    s.mean = v.empty() ? 0 : s.mean / static_cast<double>(v.size());
    return s;
}

void printRow(const std::string& name, const std::string& voice, const std::string& wpm, const std::string& expr,
              const synth::TransferErrors& p) {
    const Stats d = statsOf(p.aligned), o = statsOf(p.oracle), a = statsOf(p.sameArticulation), t = statsOf(p.timing),
                r = statsOf(p.rest);
    fmt::print("{:<12} {:<20} {:>4} {:>5} {:>6} {:>7.4f} {:>7.4f} {:>7.4f} {:>7.1f} {:>7.1f} {:>7.4f} {:>7.4f} "
               "{:>7.4f} {:>7.4f} {:>7.4f}\n",
               name, voice, wpm, expr, d.count, d.median, d.p95, d.mean, 1000 * t.median, 1000 * t.p95, o.median, o.p95,
               a.median, a.p95, r.median);
}

void runTransfer(const TransferArguments& args) {
    Result<std::vector<std::string>> lines = align::readLines(args.sentencesFile);
    if (!lines) {
        fail(lines.error().message);
        return;
    }
    if (lines->size() < static_cast<std::size_t>(args.firstSentence) + args.sentences) {
        fail(fmt::format("{} has {} sentences; --first-sentence {} --sentences {} needs more", args.sentencesFile,
                         lines->size(), args.firstSentence, args.sentences));
        return;
    }
    const std::vector<std::string> sentences(lines->begin() + args.firstSentence,
                                             lines->begin() + args.firstSentence + args.sentences);
    const synth::Identity reference =
        synth::Identity::random(synth::identitySeed(synth::Split::Training, args.reference));
    std::vector<synth::ReferenceTake> takes;
    for (const std::string& s : sentences) {
        Result<synth::ReferenceTake> take = synth::referenceTake(reference, s, kFps);
        if (!take) {
            fail(take.error().message);
            return;
        }
        takes.push_back(std::move(take).value());
    }
    fmt::print("label transfer in weight space: reference = training identity {} (seed {}, voice {}, {} wpm, "
               "expressiveness {:.2f}); {} held-out subjects x {} Harvard sentences (from #{}); {} fps; "
               "alignment: vkface align's defaults\n",
               args.reference, reference.seed, reference.voice.name, reference.voice.wordsPerMinute,
               reference.expressiveness, args.subjects, args.sentences, args.firstSentence + 1, kFps);
    fmt::print("error: per subject frame within its speech, mean |transferred - true| over the {} speech shapes\n",
               rig::kSpeechCount);
    fmt::print("{:<12} {:<20} {:>4} {:>5} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}\n",
               "subject", "voice", "wpm", "expr", "frames", "median", "p95", "mean", "t50 ms", "t95 ms", "orc50",
               "orc95", "same50", "same95", "rest50");
    align::Aligner aligner; // vkface align's defaults: 25 ms windows, 10 ms hop, mean subtraction, no band
    synth::TransferErrors all;
    for (std::uint32_t k = 0; k < args.subjects; ++k) {
        const synth::Identity subject = synth::Identity::random(synth::identitySeed(synth::Split::HeldOut, k));
        synth::TransferErrors mine;
        for (std::size_t s = 0; s < sentences.size(); ++s) {
            Result<void> done = synth::measureTransfer(takes[s], subject, sentences[s], aligner, kFps, mine);
            if (!done) {
                fail(fmt::format("held-out subject {} (seed {}), sentence \"{}\": {}", k, subject.seed, sentences[s],
                                 done.error().message));
                return;
            }
        }
        printRow(fmt::format("held-out {}", k), subject.voice.name, std::to_string(subject.voice.wordsPerMinute),
                 fmt::format("{:.2f}", subject.expressiveness), mine);
        all.append(mine);
    }
    printRow("all", "", "", "", all);
    fmt::print("(median/p95/mean: the transfer through vkface align's DTW; t50/t95: its timing error at the phonemes "
               "both voices share; orc: through the true phoneme map instead; same: that, with the subject's "
               "articulation set to the reference's; rest50: the median error of labels left at rest, for scale)\n");
    const Stats d = statsOf(all.aligned);
    fmt::print("target: median at most 0.03: {}\n", d.median <= 0.03 ? "met" : "MISSED");
}

void setupSynthTransfer(CLI::App& cmd, GlobalOptions&) {
    cmd.description("Measure label transfer by audio alignment on synthetic subjects, whose true weights are known");
    auto args = std::make_shared<TransferArguments>();
    cmd.add_option("--subjects", args->subjects, "Held-out subjects")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd.add_option("--sentences", args->sentences, "Sentences each speaks")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd.add_option("--first-sentence", args->firstSentence, "Index of the first sentence in the file")
        ->capture_default_str();
    cmd.add_option("--reference", args->reference, "Training identity index of the reference subject")
        ->capture_default_str();
    cmd.add_option("--sentences-file", args->sentencesFile, "Harvard sentences, one a line")->capture_default_str();
    cmd.callback([args] { runTransfer(*args); });
}

} // namespace

VKFACE_COMMAND(synth_transfer, setupSynthTransfer);

} // namespace vkface::tools
