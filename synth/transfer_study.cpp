#include "synth/transfer_study.hpp"

#include "align/speech_corpus.hpp"

#include <algorithm>
#include <cmath>

namespace vkface::synth {

namespace {

const Segment& sentenceOf(const Performance& p) {
    const auto it = std::find_if(p.segments.begin(), p.segments.end(),
                                 [](const Segment& s) { return s.kind == SegmentKind::Sentence; });
    VKFACE_CHECK(it != p.segments.end());
    return *it;
}

// Per subject frame within its speech: mean |transferred − true| over the speech shapes.
void frameErrors(const align::LabelTable& transferred, const Performance& subject, std::vector<double>& out) {
    const Segment& said = sentenceOf(subject);
    for (std::size_t r = 0; r < transferred.rows(); ++r) {
        const double t = transferred.times[r];
        if (t < said.start || t > said.end) {
            continue;
        }
        const Weights truth = subject.weightsAt(t);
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

align::SpokenSentence spokenOf(const Performance& p) {
    return {p.audio, p.phonemes};
}

// The true subject → reference map: through the onsets of the phonemes both voices say, and the ends of speech.
Result<align::Alignment> oracleAlignment(const Performance& reference, const Performance& subject) {
    const align::TruePoints truth = align::phonemeTruth(spokenOf(reference), spokenOf(subject));
    const Segment& r = sentenceOf(reference);
    const Segment& s = sentenceOf(subject);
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

} // namespace

Script sentenceScript(const std::string& text) {
    Script s;
    s.items.push_back({.kind = SegmentKind::Sentence, .text = text, .seconds = 0, .overlay = {}});
    return s;
}

align::LabelTable trueLabels(const Performance& p, double fps) {
    align::LabelTable t;
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        t.shapes.push_back(s);
    }
    const auto frames = static_cast<std::size_t>(std::ceil(p.audio.duration() * fps - 1e-6));
    for (std::size_t k = 0; k < frames; ++k) {
        const double time = static_cast<double>(k) / fps;
        const Weights w = p.weightsAt(time);
        t.frames.push_back(static_cast<long>(k));
        t.times.push_back(time);
        t.weights.insert(t.weights.end(), w.begin(), w.end());
        t.neutral.push_back(p.neutralAt(time));
    }
    return t;
}

Result<ReferenceTake> referenceTake(const Identity& reference, const std::string& sentence, double fps) {
    ReferenceTake take;
    VKFACE_ASSIGN(take.performance, perform(reference, sentenceScript(sentence)));
    take.labels = trueLabels(take.performance, fps);
    return take;
}

void TransferErrors::append(const TransferErrors& other) {
    for (auto [from, to] : {std::pair{&other.aligned, &aligned}, std::pair{&other.oracle, &oracle},
                            std::pair{&other.sameArticulation, &sameArticulation}, std::pair{&other.rest, &rest},
                            std::pair{&other.timing, &timing}}) {
        to->insert(to->end(), from->begin(), from->end());
    }
}

Result<void> measureTransfer(const ReferenceTake& take, const Identity& subject, const std::string& sentence,
                             align::Aligner& aligner, double fps, TransferErrors& errors) {
    const Performance& reference = take.performance;
    const align::LabelTable& referenceLabels = take.labels;
    VKFACE_ASSIGN(const Performance performed, perform(subject, sentenceScript(sentence)));
    VKFACE_ASSIGN(const align::Alignment alignment, aligner.align(reference.audio, performed.audio));
    const align::TransferOptions options{.fps = fps};
    VKFACE_ASSIGN(const align::LabelTable transferred, align::transferLabels(referenceLabels, alignment, options));
    frameErrors(transferred, performed, errors.aligned);

    const align::TruePoints truth = align::phonemeTruth(spokenOf(reference), spokenOf(performed));
    for (double e : align::absoluteErrors(alignment.subjectToReference, truth)) {
        errors.timing.push_back(e);
    }
    VKFACE_ASSIGN(const align::Alignment oracle, oracleAlignment(reference, performed));
    VKFACE_ASSIGN(const align::LabelTable carried, align::transferLabels(referenceLabels, oracle, options));
    frameErrors(carried, performed, errors.oracle);

    Identity same = subject;
    same.expressiveness = reference.identity.expressiveness;
    VKFACE_ASSIGN(const Performance alike, perform(same, sentenceScript(sentence)));
    VKFACE_ASSIGN(const align::Alignment oracleAlike, oracleAlignment(reference, alike));
    VKFACE_ASSIGN(const align::LabelTable carriedAlike, align::transferLabels(referenceLabels, oracleAlike, options));
    frameErrors(carriedAlike, alike, errors.sameArticulation);
    // How much there is to get wrong: the error of labels that stay at rest.
    align::LabelTable rest = transferred;
    std::fill(rest.weights.begin(), rest.weights.end(), 0.0f);
    frameErrors(rest, performed, errors.rest);
    return {};
}

} // namespace vkface::synth
