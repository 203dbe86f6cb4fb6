// The script a subject follows while recording training data, as the paper collected it: Harvard sentences
// read with a roughly neutral face, then each of the rig's 21 FACS mouth expressions performed twice, each
// time going from neutral to the expression, holding it about a second, and back to neutral.
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace vkface::capture {

// The Harvard sentences, one per line (blank lines skipped), e.g. ../shared/data/harvard-sentences.txt.
Result<std::vector<std::string>> loadSentences(const std::filesystem::path& path);

struct PromptStep {
    std::string instruction; // what the subject sees
    double seconds = 0;      // how long it is shown
};

struct Prompt {
    enum class Kind { Sentence, Expression };
    Kind kind = Kind::Sentence;
    std::size_t index = 0; // the sentence's line number (from 0), or the expression's rig index
    std::string name;      // the sentence, or the rig shape's name
    int repetition = 1;    // 1-based
    std::vector<PromptStep> steps;
    double seconds() const;
    // {"kind": "sentence"|"expression", "index", "name", "repetition", "step", "instruction"}, as recorded.
    nlohmann::json cue(std::size_t step) const;
};

struct PromptPlanOptions {
    std::size_t firstSentence = 0; // the paper used 30 of the 720 (its lists unnamed); default: lists 1-3
    std::size_t sentenceCount = 30;
    int repetitions = 2;
    double neutralSeconds = 1.0;
    double onsetSeconds = 1.0;   // neutral → expression
    double holdSeconds = 1.0;    // as the paper: hold about a second
    double releaseSeconds = 1.0; // back to neutral
    double sentenceSeconds = 0;  // 0: 2 s plus 0.08 s per character
};

// The session's prompts, in order: the chosen sentences, then each FACS mouth expression of the rig
// (rig::Group::FacsMouth) `repetitions` times. Fails for a sentence range past the end of `sentences`.
Result<std::vector<Prompt>> planPrompts(const std::vector<std::string>& sentences, const PromptPlanOptions& options);

} // namespace vkface::capture
