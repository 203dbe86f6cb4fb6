// vkface synth-transfer: the paper's label transfer measured where the truth is known. A reference subject
// (a training identity) and held-out subjects each speak the same Harvard sentences in their own voice and
// tempo; the reference's true weights, sampled at 30 fps in the label format, are carried to each subject
// with the code `vkface align` runs (align::Aligner, align::transferLabels, default options) and compared
// with the subject's own true weights at its frame times: the mean absolute error per frame over the 29
// speech shapes, within the subject's speech.
//
// Beside it, to say where the error comes from: the aligner's timing error at the phonemes both voices
// share; the same transfer through the true phoneme-to-phoneme time map (what is left is not timing: the
// voices' different phonemes and durations within them, articulation); and that again with the subject's
// articulation set to the reference's (what is left is the voices alone).
#include "align/aligner.hpp"
#include "align/labels.hpp"
#include "align/speech_corpus.hpp"
#include "synth/performance.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace vkface::tools {

namespace {

struct TransferArguments {
    std::uint32_t subjects = 8;
    std::uint32_t sentences = 10;
    std::uint32_t firstSentence = 0;
    std::uint32_t reference = 0; // training identity index
    std::string sentencesFile = "../shared/data/harvard-sentences.txt";
};

constexpr double kFps = 30;

synth::Script oneSentence(const std::string& text) {
    synth::Script s;
    s.items.push_back({.kind = synth::SegmentKind::Sentence, .text = text, .seconds = 0, .overlay = {}});
    return s;
}

// The performance's true weights at its video frames, covering its audio, in the label format.
align::LabelTable trueLabels(const synth::Performance& p) {
    align::LabelTable t;
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        t.shapes.push_back(s);
    }
    const auto frames = static_cast<std::size_t>(std::ceil(p.audio.duration() * kFps - 1e-6));
    for (std::size_t k = 0; k < frames; ++k) {
        const double time = static_cast<double>(k) / kFps;
        const synth::Weights w = p.weightsAt(time);
        t.frames.push_back(static_cast<long>(k));
        t.times.push_back(time);
        t.weights.insert(t.weights.end(), w.begin(), w.end());
        t.neutral.push_back(p.neutralAt(time));
    }
    return t;
}

const synth::Segment& sentenceOf(const synth::Performance& p) {
    const auto it = std::find_if(p.segments.begin(), p.segments.end(),
                                 [](const synth::Segment& s) { return s.kind == synth::SegmentKind::Sentence; });
    VKFACE_CHECK(it != p.segments.end());
    return *it;
}

// Per subject frame within its speech: mean |transferred − true| over the speech shapes.
void frameErrors(const align::LabelTable& transferred, const synth::Performance& subject, std::vector<double>& out) {
    const synth::Segment& said = sentenceOf(subject);
    for (std::size_t r = 0; r < transferred.rows(); ++r) {
        const double t = transferred.times[r];
        if (t < said.start || t > said.end) {
            continue;
        }
        const synth::Weights truth = subject.weightsAt(t);
        double sum = 0;
        for (std::size_t c = 0; c < transferred.shapes.size(); ++c) {
            const std::size_t shape = transferred.shapes[c];
            if (shape < rig::kSpeechCount) {
                sum += std::abs(transferred.weight(r, c) - truth[shape]);
            }
        }
        out.push_back(sum / static_cast<double>(rig::kSpeechCount));
    }
}

align::SpokenSentence spokenOf(const synth::Performance& p) {
    return {p.audio, p.phonemes};
}

// The true subject → reference map: through the onsets of the phonemes both voices say, and the ends of speech.
Result<align::Alignment> oracleAlignment(const synth::Performance& reference, const synth::Performance& subject) {
    const align::TruePoints truth = align::phonemeTruth(spokenOf(reference), spokenOf(subject));
    const synth::Segment& r = sentenceOf(reference);
    const synth::Segment& s = sentenceOf(subject);
    std::vector<double> x{s.start}, y{r.start};
    for (std::size_t k = 0; k < truth.subject.size(); ++k) {
        if (truth.subject[k] > x.back() && truth.reference[k] >= y.back() && truth.subject[k] < s.end) {
            x.push_back(truth.subject[k]);
            y.push_back(truth.reference[k]);
        }
    }
    if (s.end > x.back()) {
        x.push_back(s.end);
        y.push_back(std::max(r.end, y.back()));
    }
    align::Alignment a;
    VKFACE_ASSIGN(a.subjectToReference, align::TimeMap::fromKnots(std::move(x), std::move(y)));
    a.referenceDuration = reference.audio.duration();
    a.subjectDuration = subject.audio.duration();
    return a;
}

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

struct Pooled {
    std::vector<double> dtw, oracle, sameArticulation, timing, rest;
};

Result<void> measurePair(const synth::Performance& reference, const align::LabelTable& referenceLabels,
                         const synth::Identity& subject, const std::string& sentence, align::Aligner& aligner,
                         Pooled& pooled) {
    VKFACE_ASSIGN(const synth::Performance performed, synth::perform(subject, oneSentence(sentence)));
    VKFACE_ASSIGN(const align::Alignment alignment, aligner.align(reference.audio, performed.audio));
    const align::TransferOptions options{.fps = kFps};
    VKFACE_ASSIGN(const align::LabelTable transferred, align::transferLabels(referenceLabels, alignment, options));
    frameErrors(transferred, performed, pooled.dtw);

    const align::TruePoints truth = align::phonemeTruth(spokenOf(reference), spokenOf(performed));
    for (double e : align::absoluteErrors(alignment.subjectToReference, truth)) {
        pooled.timing.push_back(e);
    }
    VKFACE_ASSIGN(const align::Alignment oracle, oracleAlignment(reference, performed));
    VKFACE_ASSIGN(const align::LabelTable carried, align::transferLabels(referenceLabels, oracle, options));
    frameErrors(carried, performed, pooled.oracle);

    synth::Identity same = subject;
    same.expressiveness = reference.identity.expressiveness;
    VKFACE_ASSIGN(const synth::Performance alike, synth::perform(same, oneSentence(sentence)));
    VKFACE_ASSIGN(const align::Alignment oracleAlike, oracleAlignment(reference, alike));
    VKFACE_ASSIGN(const align::LabelTable carriedAlike, align::transferLabels(referenceLabels, oracleAlike, options));
    frameErrors(carriedAlike, alike, pooled.sameArticulation);
    // How much there is to get wrong: the error of labels that stay at rest.
    align::LabelTable rest = transferred;
    std::fill(rest.weights.begin(), rest.weights.end(), 0.0f);
    frameErrors(rest, performed, pooled.rest);
    return {};
}

void printRow(const std::string& name, const std::string& voice, const std::string& wpm, const std::string& expr,
              const Pooled& p) {
    const Stats d = statsOf(p.dtw), o = statsOf(p.oracle), a = statsOf(p.sameArticulation), t = statsOf(p.timing),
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
    std::vector<synth::Performance> referencePerformances;
    std::vector<align::LabelTable> referenceLabels;
    for (const std::string& s : sentences) {
        Result<synth::Performance> p = synth::perform(reference, oneSentence(s));
        if (!p) {
            fail(p.error().message);
            return;
        }
        referenceLabels.push_back(trueLabels(p.value()));
        referencePerformances.push_back(std::move(p).value());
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
    Pooled all;
    for (std::uint32_t k = 0; k < args.subjects; ++k) {
        const synth::Identity subject = synth::Identity::random(synth::identitySeed(synth::Split::HeldOut, k));
        Pooled mine;
        for (std::size_t s = 0; s < sentences.size(); ++s) {
            Result<void> done =
                measurePair(referencePerformances[s], referenceLabels[s], subject, sentences[s], aligner, mine);
            if (!done) {
                fail(fmt::format("held-out subject {} (seed {}), sentence \"{}\": {}", k, subject.seed, sentences[s],
                                 done.error().message));
                return;
            }
        }
        printRow(fmt::format("held-out {}", k), subject.voice.name, std::to_string(subject.voice.wordsPerMinute),
                 fmt::format("{:.2f}", subject.expressiveness), mine);
        for (auto [from, to] : {std::pair{&mine.dtw, &all.dtw}, std::pair{&mine.oracle, &all.oracle},
                                std::pair{&mine.sameArticulation, &all.sameArticulation},
                                std::pair{&mine.timing, &all.timing}, std::pair{&mine.rest, &all.rest}}) {
            to->insert(to->end(), from->begin(), from->end());
        }
    }
    printRow("all", "", "", "", all);
    fmt::print("(median/p95/mean: the transfer through vkface align's DTW; t50/t95: its timing error at the phonemes "
               "both voices share; orc: through the true phoneme map instead; same: that, with the subject's "
               "articulation set to the reference's; rest50: the median error of labels left at rest, for scale)\n");
    const Stats d = statsOf(all.dtw);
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

VKFACE_COMMAND_NAMED(synthTransfer, "synth-transfer", setupSynthTransfer);

} // namespace vkface::tools
