// The paper's label transfer (Section 4) measured where the truth is known: a reference subject's true
// weights, sampled at the video rate in the label format, carried to another subject speaking the same
// sentence with the code `vkface align` runs (align::Aligner, align::transferLabels), and compared with
// that subject's own true weights. `vkface synth-transfer` prints the study over held-out subjects.
#pragma once

#include "align/aligner.hpp"
#include "align/labels.hpp"
#include "synth/performance.hpp"

#include <string>
#include <vector>

namespace vkface::synth {

// A script of one sentence, with neutral stretches around it.
Script sentenceScript(const std::string& text);

// The performance's true weights (all 57 shapes, rig order) and neutral flag at frames k / fps covering its
// audio: the labels an artist would have made of it, in the dataset label format.
align::LabelTable trueLabels(const Performance& performance, double fps);

// The reference's take of one sentence: its performance and its labels.
struct ReferenceTake {
    Performance performance;
    align::LabelTable labels;
};
Result<ReferenceTake> referenceTake(const Identity& reference, const std::string& sentence, double fps);

// Per subject video frame within its speech: the mean absolute difference over the 29 speech shapes between
// labels and the subject's true weights. `timing` holds the aligner's absolute timing errors (seconds) at
// the phonemes both voices say.
struct TransferErrors {
    std::vector<double> aligned;          // labels carried by vkface align's audio alignment
    std::vector<double> oracle;           // carried through the true phoneme-to-phoneme time map instead
    std::vector<double> sameArticulation; // that, with the subject's articulation set to the reference's
    std::vector<double> rest;             // labels left at rest: how much there is to get wrong
    std::vector<double> timing;

    void append(const TransferErrors& other);
};

// `subject` says `sentence` (the reference take's); its labels are transferred from the take's and scored.
Result<void> measureTransfer(const ReferenceTake& reference, const Identity& subject, const std::string& sentence,
                             align::Aligner& aligner, double fps, TransferErrors& errors);

} // namespace vkface::synth
