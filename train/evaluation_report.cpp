// An evaluation as JSON and as a table (evaluation.hpp).
#include "train/evaluation.hpp"

#include <fmt/format.h>

namespace vkface::train {

namespace {

using nlohmann::json;

json rangeJson(const RangeCount& r) {
    return {{"values", r.values}, {"outside", r.outside}, {"share_outside", r.share()},
            {"min", r.min},       {"max", r.max},         {"all_inside", r.allInside()}};
}

json optionalNumber(const std::optional<double>& v) {
    return v ? json(*v) : json(nullptr);
}

json expressionJson(const ExpressionReport& r) {
    json shapes = json::array();
    for (const ShapeError& s : r.shapes) {
        shapes.push_back({{"name", s.name},
                          {"group", rig::groupName(s.group)},
                          {"mae", s.mae},
                          {"max_error", s.maxError},
                          {"gated_mae", optionalNumber(s.gatedMae)}});
    }
    json groups = json::object();
    for (const GroupError& g : r.groups) {
        groups[rig::groupName(g.group)] = {{"shapes", g.shapes},
                                           {"mae", g.mae},
                                           {"mae_clamped", g.maeClamped},
                                           {"at_rest_mae", g.atRest},
                                           {"gated_mae", optionalNumber(g.gatedMae)}};
    }
    json segments = json::object();
    for (const auto& [kind, s] : r.segments) {
        segments[kind] = {{"frames", s.frames}, {"mae_clamped", s.maeClamped}, {"at_rest_mae", s.atRest}};
    }
    return {{"network", face::kindName(r.kind)},
            {"file", r.file},
            {"frames", r.frames},
            {"mae", r.mae},
            {"mae_clamped", r.maeClamped},
            {"at_rest_mae", r.atRest},
            {"explained_variance", r.explained},
            {"segments", segments},
            {"groups", groups},
            {"shapes", shapes},
            {"range", rangeJson(r.range)}};
}

json gatedJson(const GatedError& e) {
    return {{"frames", e.frames}, {"mae_ungated", e.ungated}, {"mae_gated", e.gated}};
}

std::string optionalText(const std::optional<double>& v) {
    return v ? fmt::format("{:8.4f}", *v) : std::string(8, ' ');
}

void appendExpression(std::string& out, const ExpressionReport& r) {
    const bool gated = !r.groups.empty() && r.groups.front().gatedMae.has_value();
    out += fmt::format("\n{} network ({}), {} frames: mean absolute error {:.4f} (outputs clamped to [0, 1]: "
                       "{:.4f}; answering 0 everywhere: {:.4f}), variance explained {:.3f}\n",
                       face::kindName(r.kind), r.file, r.frames, r.mae, r.maeClamped, r.atRest, r.explained);
    out += fmt::format("  {:<12} {:>6} {:>8} {:>8} {:>8}{}\n", "group", "shapes", "MAE", "clamped", "at rest",
                       gated ? "    gated" : "");
    for (const GroupError& g : r.groups) {
        out += fmt::format("  {:<12} {:>6} {:8.4f} {:8.4f} {:8.4f} {}\n", rig::groupName(g.group), g.shapes, g.mae,
                           g.maeClamped, g.atRest, gated ? optionalText(g.gatedMae) : "");
    }
    out += "  by segment (clamped MAE, at rest):";
    for (const auto& [kind, s] : r.segments) {
        out += fmt::format(" {} {:.4f} ({:.4f}, {} frames);", kind, s.maeClamped, s.atRest, s.frames);
    }
    out += "\n";
    out += fmt::format("  {:<24} {:<11} {:>8} {:>8}{}\n", "shape", "group", "MAE", "max", gated ? "    gated" : "");
    for (const ShapeError& s : r.shapes) {
        out += fmt::format("  {:<24} {:<11} {:8.4f} {:8.4f} {}\n", s.name, rig::groupName(s.group), s.mae, s.maxError,
                           gated ? optionalText(s.gatedMae) : "");
    }
    out += fmt::format("  outputs outside [0, 1]: {} of {} ({:.2f}%), range [{:.3f}, {:.3f}]\n", r.range.outside,
                       r.range.values, 100 * r.range.share(), r.range.min, r.range.max);
}

} // namespace

json toJson(const Evaluation& e) {
    json j = {{"model", e.model},
              {"dataset", e.dataset},
              {"split", evalSplitName(e.split)},
              {"weights_in_range", e.weightsInRange()},
              {"mouth", nullptr},
              {"eye", nullptr},
              {"neutral", nullptr},
              {"gate", nullptr}};
    if (e.mouth) {
        j["mouth"] = expressionJson(*e.mouth);
    }
    if (e.eye) {
        j["eye"] = expressionJson(*e.eye);
    }
    if (e.neutral) {
        const NeutralReport& n = *e.neutral;
        j["neutral"] = {{"file", n.file},
                        {"frames", n.frames},
                        {"expressive_frames", n.expressiveFrames},
                        {"true_positives", n.truePositives},
                        {"true_negatives", n.trueNegatives},
                        {"accuracy", n.accuracy()}};
        nlohmann::json bands = nlohmann::json::array();
        for (std::size_t b = 0; b < n.bandFrames.size(); ++b) {
            bands.push_back({{"strongest_from", NeutralReport::kStrengthBands[b]},
                             {"strongest_below", std::min(1.0f, NeutralReport::kStrengthBands[b + 1])},
                             {"frames", n.bandFrames[b]},
                             {"recognised", n.bandRecognised[b]}});
        }
        j["neutral"]["expressive_by_strength"] = bands;
    }
    if (e.gate) {
        const GateReport& g = *e.gate;
        j["gate"] = {{"alpha", g.controls.alpha},
                     {"beta", g.controls.beta},
                     {"neutral_frames", gatedJson(g.neutralFrames)},
                     {"expressive_frames", gatedJson(g.expressiveFrames)},
                     {"all_frames", gatedJson(g.allFrames)},
                     {"range", rangeJson(g.range)}};
    }
    return j;
}

std::string formatReport(const Evaluation& e) {
    std::string out = fmt::format("evaluation of {} on {} ({} frames)\n", e.model, e.dataset, evalSplitName(e.split));
    if (e.mouth) {
        appendExpression(out, *e.mouth);
    }
    if (e.eye) {
        appendExpression(out, *e.eye);
    }
    if (e.neutral) {
        const NeutralReport& n = *e.neutral;
        out += fmt::format("\nneutral network ({}), {} frames: accuracy {:.2f}% ({} of {} expressive and {} of {} "
                           "neutral frames recognised)\n",
                           n.file, n.frames, 100 * n.accuracy(), n.truePositives, n.expressiveFrames, n.trueNegatives,
                           n.frames - n.expressiveFrames);
        out += "  expressive frames recognised, by their strongest lower-face weight:";
        for (std::size_t b = 0; b < n.bandFrames.size(); ++b) {
            if (n.bandFrames[b]) {
                out +=
                    fmt::format(" [{:.2f}, {:.2f}) {:.1f}% of {};", NeutralReport::kStrengthBands[b],
                                std::min(1.0f, NeutralReport::kStrengthBands[b + 1]),
                                100.0 * static_cast<double>(n.bandRecognised[b]) / static_cast<double>(n.bandFrames[b]),
                                n.bandFrames[b]);
            }
        }
        out += "\n";
    }
    if (e.gate) {
        const GateReport& g = *e.gate;
        out += fmt::format("\nmouth weights through the gate (alpha {}, beta {}): mean absolute error\n",
                           g.controls.alpha, g.controls.beta);
        out += fmt::format("  {:<18} {:>7} {:>9} {:>9}\n", "frames", "count", "ungated", "gated");
        for (const auto& [name, ge] : {std::pair{"neutral", &g.neutralFrames},
                                       std::pair{"expressive", &g.expressiveFrames}, std::pair{"all", &g.allFrames}}) {
            out += fmt::format("  {:<18} {:>7} {:9.4f} {:9.4f}\n", name, ge->frames, ge->ungated, ge->gated);
        }
        out += fmt::format("  gated weights outside [0, 1]: {} of {} ({:.2f}%)\n", g.range.outside, g.range.values,
                           100 * g.range.share());
    }
    out += fmt::format("\nall network outputs in [0, 1]: {}{}\n", e.weightsInRange() ? "yes" : "no",
                       e.weightsInRange() ? ""
                                          : " (the face model clamps them before any sink or the renderer reads them: "
                                            "the gate the mouth's, a unit-range op the eye's; the MAE above is of "
                                            "the clamped values)");
    return out;
}

} // namespace vkface::train
