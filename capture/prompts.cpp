#include "capture/prompts.hpp"

#include "rig/rig.hpp"

#include <fmt/format.h>
#include <fstream>

namespace vkface::capture {

Result<std::vector<std::string>> loadSentences(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot read the sentence list {} (the Harvard sentences, one per line; "
                                     "pass its path with --sentences)",
                                     path.string()));
    }
    std::vector<std::string> sentences;
    for (std::string line; std::getline(in, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
            line.pop_back();
        }
        if (!line.empty()) {
            sentences.push_back(std::move(line));
        }
    }
    if (sentences.empty()) {
        return makeError(fmt::format("the sentence list {} is empty", path.string()));
    }
    return sentences;
}

double Prompt::seconds() const {
    double total = 0;
    for (const PromptStep& s : steps) {
        total += s.seconds;
    }
    return total;
}

nlohmann::json Prompt::cue(std::size_t step) const {
    VKFACE_CHECK(step < steps.size());
    return {{"kind", kind == Kind::Sentence ? "sentence" : "expression"},
            {"index", index},
            {"name", name},
            {"repetition", repetition},
            {"step", step},
            {"instruction", steps[step].instruction}};
}

Result<std::vector<Prompt>> planPrompts(const std::vector<std::string>& sentences, const PromptPlanOptions& options) {
    if (options.firstSentence + options.sentenceCount > sentences.size()) {
        return makeError(fmt::format("sentences {} to {} were asked for, but the list has {}",
                                     options.firstSentence + 1, options.firstSentence + options.sentenceCount,
                                     sentences.size()));
    }
    if (options.repetitions < 1) {
        return makeError("each expression needs at least one repetition");
    }
    std::vector<Prompt> prompts;
    for (std::size_t i = 0; i < options.sentenceCount; ++i) {
        const std::size_t line = options.firstSentence + i;
        const std::string& text = sentences[line];
        const double seconds =
            options.sentenceSeconds > 0 ? options.sentenceSeconds : 2.0 + 0.08 * static_cast<double>(text.size());
        Prompt p;
        p.kind = Prompt::Kind::Sentence;
        p.index = line;
        p.name = text;
        p.steps = {{"Relax your face.", options.neutralSeconds},
                   {fmt::format("Read aloud, keeping a neutral face: \"{}\"", text), seconds}};
        prompts.push_back(std::move(p));
    }
    const auto shapes = rig::shapes();
    for (std::size_t index = 0; index < shapes.size(); ++index) {
        const rig::Blendshape& shape = shapes[index];
        if (shape.group != rig::Group::FacsMouth) {
            continue;
        }
        for (int rep = 1; rep <= options.repetitions; ++rep) {
            Prompt p;
            p.kind = Prompt::Kind::Expression;
            p.index = index;
            p.name = std::string(shape.name);
            p.repetition = rep;
            p.steps = {
                {"Relax your face.", options.neutralSeconds},
                {fmt::format("Slowly make the expression {}: {}", shape.name, shape.description), options.onsetSeconds},
                {fmt::format("Hold it: {}", shape.description), options.holdSeconds},
                {"Slowly return to a neutral face.", options.releaseSeconds}};
            prompts.push_back(std::move(p));
        }
    }
    return prompts;
}

} // namespace vkface::capture
