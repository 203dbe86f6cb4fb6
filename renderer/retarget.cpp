#include "renderer/retarget.hpp"

#include "rig/rig.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace vkface::renderer {

namespace {

std::string canonical(std::string_view name) {
    std::string out;
    for (char c : name) {
        if (std::isalnum(static_cast<unsigned char>(c))) {
            out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        }
    }
    return out;
}

// Every name of every rig shape, canonical, to its shape.
const std::unordered_map<std::string, std::size_t>& nameTable() {
    static const std::unordered_map<std::string, std::size_t> table = [] {
        std::unordered_map<std::string, std::size_t> t;
        const auto shapes = rig::shapes();
        for (std::size_t i = 0; i < shapes.size(); ++i) {
            auto add = [&](std::string_view n) {
                if (!n.empty()) {
                    const auto [it, inserted] = t.emplace(canonical(n), i);
                    VKFACE_CHECK_MSG(inserted || it->second == i, "two rig shapes share a name");
                }
            };
            add(shapes[i].name);
            for (std::string_view n : shapes[i].arkit) {
                add(n);
            }
            for (std::string_view n : shapes[i].unified) {
                add(n);
            }
        }
        return t;
    }();
    return table;
}

struct SideSplit {
    std::string_view base;
    const char* side = nullptr; // "left" or "right"
};

bool endsWithNoCase(std::string_view s, std::string_view suffix) {
    if (s.size() < suffix.size()) {
        return false;
    }
    for (std::size_t i = 0; i < suffix.size(); ++i) {
        if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) {
            return false;
        }
    }
    return true;
}

// "browInnerUp_L" → {"browInnerUp", "left"}; "MouthSmileRight" → {"MouthSmile", "right"}.
std::optional<SideSplit> splitSide(std::string_view name) {
    for (const char* side : {"left", "right"}) {
        const std::string_view word = side;
        for (const char sep : {'_', '.', '-', ' '}) {
            const char letter[2] = {sep, word[0]};
            if (endsWithNoCase(name, std::string_view(letter, 2))) {
                return SideSplit{name.substr(0, name.size() - 2), side};
            }
            const std::string sepWord = std::string(1, sep) + std::string(word);
            if (endsWithNoCase(name, sepWord)) {
                return SideSplit{name.substr(0, name.size() - sepWord.size()), side};
            }
        }
        if (endsWithNoCase(name, word) && name.size() > word.size()) {
            return SideSplit{name.substr(0, name.size() - word.size()), side};
        }
    }
    return std::nullopt;
}

Result<std::size_t> resolveRigName(std::string_view name, std::string_view what) {
    if (std::optional<NameMatch> m = matchRigName(name)) {
        return m->shape;
    }
    return makeError(fmt::format("{}: '{}' is not a rig shape, nor an ARKit or Unified Expressions name of one "
                                 "(the rig's shapes are listed by `vkface rig`, or in rig/rig.cpp)",
                                 what, name));
}

Result<glm::vec3> parsePoint(const nlohmann::json& j, std::string_view what) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number()) {
        return makeError(fmt::format("{} must be an array of three numbers (metres), e.g. [0, -0.07, 0.1]", what));
    }
    const glm::dvec3 p(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
    // Landmarks are points on a head, in metres: anything past 100 m (or not finite) is a broken file.
    for (int i = 0; i < 3; ++i) {
        if (!(std::abs(p[i]) <= 100.0)) {
            return makeError(fmt::format("{}: {} is not a coordinate on a head (metres, within ±100)", what, p[i]));
        }
    }
    return glm::vec3(p);
}

} // namespace

std::vector<float> RetargetMatrix::apply(std::span<const float> input) const {
    VKFACE_CHECK(input.size() == inputCount);
    std::vector<float> out(bias);
    for (std::uint32_t t = 0; t < targetCount(); ++t) {
        for (std::uint32_t k = rowStart[t]; k < rowStart[t + 1]; ++k) {
            out[t] += value[k] * input[column[k]];
        }
    }
    return out;
}

RetargetMatrix identityRetarget(std::uint32_t targetCount) {
    RetargetMatrix m;
    m.inputCount = targetCount;
    m.bias.assign(targetCount, 0.0f);
    for (std::uint32_t t = 0; t < targetCount; ++t) {
        m.column.push_back(t);
        m.value.push_back(1.0f);
        m.rowStart.push_back(t + 1);
    }
    return m;
}

std::optional<NameMatch> matchRigName(std::string_view name) {
    const auto& table = nameTable();
    if (auto it = table.find(canonical(name)); it != table.end()) {
        return NameMatch{it->second, false};
    }
    if (std::optional<SideSplit> split = splitSide(name)) {
        const std::string base = canonical(split->base);
        if (auto it = table.find(base + split->side); it != table.end()) {
            return NameMatch{it->second, false};
        }
        if (auto it = table.find(base); it != table.end()) {
            return NameMatch{it->second, true};
        }
    }
    return std::nullopt;
}

// A target driven more than this many times as hard as a rig shape is a typo, not a mapping.
constexpr double kMaxCoefficient = 100;

Result<NameMapping> parseNameMapping(std::string_view text, std::string_view what) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        // parse_error, and out_of_range for numbers no double holds (1e400).
        return makeError(fmt::format("{} is not valid JSON: {}", what, e.what()));
    }
    if (!j.is_object()) {
        return makeError(fmt::format("{} must hold a JSON object with \"targets\" (and optionally \"ignore\" and "
                                     "\"landmarks\")",
                                     what));
    }
    NameMapping out;
    for (const auto& [key, value] : j.items()) {
        if (key != "targets" && key != "ignore" && key != "landmarks") {
            return makeError(
                fmt::format("{}: unknown key \"{}\" (expected \"targets\", \"ignore\" or \"landmarks\")", what, key));
        }
    }
    if (j.contains("targets")) {
        if (!j["targets"].is_object()) {
            return makeError(fmt::format("{}: \"targets\" must be an object of target name → rig shape", what));
        }
        for (const auto& [target, value] : j["targets"].items()) {
            const std::string where = fmt::format("{}, target \"{}\"", what, target);
            std::vector<std::pair<std::size_t, float>> terms;
            if (value.is_string()) {
                VKFACE_ASSIGN(std::size_t shape, resolveRigName(value.get<std::string>(), where));
                terms.emplace_back(shape, 1.0f);
            } else if (value.is_object()) {
                for (const auto& [shapeName, coefficient] : value.items()) {
                    if (!coefficient.is_number()) {
                        return makeError(
                            fmt::format("{}: the coefficient of \"{}\" must be a number", where, shapeName));
                    }
                    const double c = coefficient.get<double>();
                    if (!(std::abs(c) <= kMaxCoefficient)) {
                        return makeError(
                            fmt::format("{}: the coefficient of \"{}\" is {}, but must be within [-{}, {}]", where,
                                        shapeName, c, kMaxCoefficient, kMaxCoefficient));
                    }
                    VKFACE_ASSIGN(std::size_t shape, resolveRigName(shapeName, where));
                    terms.emplace_back(shape, static_cast<float>(c));
                }
            } else {
                return makeError(
                    fmt::format("{}: expected a rig shape name or an object of rig shape → coefficient", where));
            }
            out.targets[target] = std::move(terms);
        }
    }
    if (j.contains("ignore")) {
        if (!j["ignore"].is_array()) {
            return makeError(fmt::format("{}: \"ignore\" must be an array of target names", what));
        }
        for (const auto& name : j["ignore"]) {
            if (!name.is_string()) {
                return makeError(fmt::format("{}: \"ignore\" must hold target names (strings)", what));
            }
            out.ignore.push_back(name.get<std::string>());
        }
    }
    if (j.contains("landmarks")) {
        const auto& l = j["landmarks"];
        if (!l.is_object()) {
            return makeError(fmt::format("{}: \"landmarks\" must be an object", what));
        }
        for (const auto& [key, value] : l.items()) {
            const std::string where = fmt::format("{}: landmark \"{}\"", what, key);
            VKFACE_ASSIGN(glm::vec3 p, parsePoint(value, where));
            if (key == "mouth") {
                out.mouth = p;
            } else if (key == "leftEye") {
                out.leftEye = p;
            } else if (key == "rightEye") {
                out.rightEye = p;
            } else {
                return makeError(fmt::format("{} is unknown (expected mouth, leftEye or rightEye)", where));
            }
        }
    }
    return out;
}

Result<NameMapping> loadNameMapping(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(
            fmt::format("cannot open the mapping file {} (does it exist, and may it be read?)", path.string()));
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parseNameMapping(text.str(), fmt::format("the mapping file {}", path.string()));
}

std::string RetargetReport::missingWarning() const {
    if (missingRigShapes.empty()) {
        return {};
    }
    std::string list;
    for (const std::string& s : missingRigShapes) {
        list += (list.empty() ? "" : ", ") + s;
    }
    return fmt::format("the avatar has no targets for {} of the rig's {} shapes (they will not move it): {}",
                       missingRigShapes.size(), rig::kShapeCount, list);
}

Result<Retargeting> retargetToRig(const AvatarMesh& mesh, const NameMapping* mapping) {
    const std::size_t targetCount = mesh.targets.size();
    std::vector<std::vector<std::pair<std::size_t, float>>> rows(targetCount);
    std::vector<bool> ignored(targetCount, false);

    if (mapping) {
        auto findTarget = [&](const std::string& name) -> Result<std::size_t> {
            if (std::optional<std::size_t> t = mesh.targetIndex(name)) {
                return *t;
            }
            return makeError(fmt::format("the mapping file names the target '{}', which avatar '{}' does not have "
                                         "(`vkface render --list-targets` shows its targets)",
                                         name, mesh.name));
        };
        for (const auto& [name, terms] : mapping->targets) {
            VKFACE_ASSIGN(std::size_t t, findTarget(name));
            rows[t] = terms;
        }
        for (const std::string& name : mapping->ignore) {
            VKFACE_ASSIGN(std::size_t t, findTarget(name));
            ignored[t] = true;
            rows[t].clear();
        }
    }
    for (std::size_t t = 0; t < targetCount; ++t) {
        const bool mapped = mapping && mapping->targets.count(mesh.targets[t].name) > 0;
        if (mapped || ignored[t]) {
            continue;
        }
        if (std::optional<NameMatch> m = matchRigName(mesh.targets[t].name)) {
            rows[t].emplace_back(m->shape, 1.0f);
        }
    }

    Retargeting out;
    RetargetMatrix& m = out.matrix;
    m.inputCount = static_cast<std::uint32_t>(rig::kShapeCount);
    m.bias.assign(targetCount, 0.0f);
    std::vector<bool> shapeUsed(rig::kShapeCount, false);
    for (std::size_t t = 0; t < targetCount; ++t) {
        for (const auto& [shape, coefficient] : rows[t]) {
            m.column.push_back(static_cast<std::uint32_t>(shape));
            m.value.push_back(coefficient);
            shapeUsed[shape] = true;
        }
        m.rowStart.push_back(static_cast<std::uint32_t>(m.column.size()));
        if (rows[t].empty()) {
            m.bias[t] = mesh.defaultWeights[t];
            out.report.undrivenTargets.push_back(mesh.targets[t].name);
        } else {
            ++out.report.drivenTargets;
        }
    }
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        if (!shapeUsed[s]) {
            out.report.missingRigShapes.emplace_back(rig::shapes()[s].name);
        }
    }
    return out;
}

} // namespace vkface::renderer
