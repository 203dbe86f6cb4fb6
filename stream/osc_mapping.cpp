#include "stream/osc_mapping.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace vkface::stream {

namespace {

using nlohmann::json;

// The mouth addresses VRCFaceTracking's Babble module reads (and Baballonia sends): 45 names, Babble's
// spelling of the Unified Expressions it drives. A rig shape is sent to those of its names found here.
constexpr std::string_view kBabbleMouth[] = {
    "cheekPuffLeft",    "cheekPuffRight",    "cheekSuckLeft",      "cheekSuckRight",      "jawOpen",
    "jawForward",       "jawLeft",           "jawRight",           "noseSneerLeft",       "noseSneerRight",
    "mouthFunnel",      "mouthPucker",       "mouthLeft",          "mouthRight",          "mouthRollUpper",
    "mouthRollLower",   "mouthShrugUpper",   "mouthShrugLower",    "mouthClose",          "mouthSmileLeft",
    "mouthSmileRight",  "mouthFrownLeft",    "mouthFrownRight",    "mouthDimpleLeft",     "mouthDimpleRight",
    "mouthUpperUpLeft", "mouthUpperUpRight", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthPressLeft",
    "mouthPressRight",  "mouthStretchLeft",  "mouthStretchRight",  "tongueOut",           "tongueUp",
    "tongueDown",       "tongueLeft",        "tongueRight",        "tongueRoll",          "tongueBendDown",
    "tongueCurlUp",     "tongueSquish",      "tongueFlat",         "tongueTwistLeft",     "tongueTwistRight",
};
static_assert(std::size(kBabbleMouth) == 45);

// Babble's eye addresses carry the lid's openness (1 open, 0 closed), the complement of our blink.
struct BabbleEye {
    std::string_view shape, address;
};
constexpr BabbleEye kBabbleEyes[] = {{"eyeBlinkLeft", "/LeftEyeLid"}, {"eyeBlinkRight", "/RightEyeLid"}};

bool isBabbleMouth(std::string_view name) {
    return std::find(std::begin(kBabbleMouth), std::end(kBabbleMouth), name) != std::end(kBabbleMouth);
}

std::string lowerCamel(std::string_view name) {
    std::string s(name);
    if (!s.empty() && s[0] >= 'A' && s[0] <= 'Z') {
        s[0] = static_cast<char>(s[0] - 'A' + 'a');
    }
    return s;
}

std::vector<OscTarget> babbleTargets(const rig::Blendshape& shape) {
    for (const BabbleEye& eye : kBabbleEyes) {
        if (eye.shape == shape.name) {
            return {OscTarget{std::string(eye.address), -1.0f, 1.0f}};
        }
    }
    // ARKit's names first (Babble's mouth names are ARKit's where ARKit has the shape), then the Unified
    // names in lower camel case (the split cheeks, the tongue).
    std::vector<OscTarget> targets;
    for (std::string_view name : shape.arkit) {
        if (!name.empty() && isBabbleMouth(name)) {
            targets.push_back({"/" + std::string(name)});
        }
    }
    if (targets.empty()) {
        for (std::string_view name : shape.unified) {
            if (!name.empty() && isBabbleMouth(lowerCamel(name))) {
                targets.push_back({"/" + lowerCamel(name)});
            }
        }
    }
    return targets;
}

std::vector<OscTarget> vrchatTargets(const rig::Blendshape& shape) {
    std::vector<OscTarget> targets;
    for (std::string_view name : shape.unified) {
        if (!name.empty()) {
            targets.push_back({"/avatar/parameters/v2/" + std::string(name)});
        }
    }
    return targets;
}

Result<OscTarget> parseTarget(const json& j, const std::string& where) {
    OscTarget t;
    if (j.is_string()) {
        t.address = j.get<std::string>();
    } else if (j.is_object()) {
        for (const auto& [key, value] : j.items()) {
            if (key != "address" && key != "scale" && key != "offset") {
                return makeError(fmt::format("{}: unknown field \"{}\" (an address takes \"address\", \"scale\" and "
                                             "\"offset\")",
                                             where, key));
            }
        }
        if (!j.contains("address") || !j["address"].is_string()) {
            return makeError(fmt::format("{}: needs \"address\", a string such as \"/jawOpen\"", where));
        }
        t.address = j["address"].get<std::string>();
        for (const char* field : {"scale", "offset"}) {
            if (j.contains(field)) {
                const json& v = j[field];
                if (!v.is_number() || !std::isfinite(v.get<double>())) {
                    return makeError(fmt::format("{}.{}: expected a finite number", where, field));
                }
                (std::string_view(field) == "scale" ? t.scale : t.offset) = v.get<float>();
            }
        }
    } else {
        return makeError(fmt::format("{}: expected an address (\"/name\"), an object {{\"address\", \"scale\", "
                                     "\"offset\"}}, a list of them, or null to send nothing",
                                     where));
    }
    if (t.address.empty() || t.address[0] != '/' || std::any_of(t.address.begin(), t.address.end(), [](char c) {
            return c <= ' ' || c == '#' || c == ',' || c == '*' || c == '?' || c > '~';
        })) {
        return makeError(fmt::format("{}: \"{}\" is not an OSC address: it must start with '/' and hold no spaces or "
                                     "any of # , * ?",
                                     where, t.address));
    }
    return t;
}

} // namespace

const char* oscSchemeName(OscScheme scheme) {
    return scheme == OscScheme::Babble ? "babble" : "vrchat";
}

Result<OscScheme> parseOscScheme(std::string_view name) {
    if (name == "babble") {
        return OscScheme::Babble;
    }
    if (name == "vrchat") {
        return OscScheme::VrchatV2;
    }
    return makeError(fmt::format("unknown OSC scheme '{}': use 'babble' or 'vrchat'", name));
}

std::uint16_t defaultOscPort(OscScheme scheme) {
    return scheme == OscScheme::Babble ? kBabblePort : kVrchatPort;
}

std::size_t OscMapping::addressCount() const {
    std::size_t n = 0;
    for (const auto& targets : shapes) {
        n += targets.size();
    }
    return n;
}

OscMapping defaultOscMapping(OscScheme scheme) {
    OscMapping mapping;
    const auto rigShapes = rig::shapes();
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        mapping.shapes[i] = scheme == OscScheme::Babble ? babbleTargets(rigShapes[i]) : vrchatTargets(rigShapes[i]);
    }
    return mapping;
}

Result<OscMapping> parseOscMapping(std::string_view text, std::string_view source, OscMapping base) {
    json root;
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
        return makeError(fmt::format("{}: not valid JSON (at byte {}): {}", source, e.byte, e.what()));
    }
    if (!root.is_object()) {
        return makeError(fmt::format("{}: expected a JSON object with \"shapes\"", source));
    }
    for (const auto& [key, value] : root.items()) {
        if (key != "replace" && key != "shapes") {
            return makeError(
                fmt::format("{}: unknown field \"{}\" (a mapping has \"replace\" and \"shapes\")", source, key));
        }
    }
    if (root.contains("replace")) {
        if (!root["replace"].is_boolean()) {
            return makeError(fmt::format("{}: replace: expected true or false", source));
        }
        if (root["replace"].get<bool>()) {
            base.shapes = {};
        }
    }
    if (!root.contains("shapes") || !root["shapes"].is_object()) {
        return makeError(fmt::format("{}: shapes: expected an object from rig shape names to addresses", source));
    }
    for (const auto& [name, value] : root["shapes"].items()) {
        const std::string where = fmt::format("{}: shapes.{}", source, name);
        const std::optional<std::size_t> index = rig::indexOf(name);
        if (!index) {
            return makeError(
                fmt::format("{}: \"{}\" is not a rig shape (`vkface osc --list` shows them)", where, name));
        }
        std::vector<OscTarget> targets;
        if (value.is_null() || (value.is_boolean() && !value.get<bool>())) {
            // not sent
        } else if (value.is_array()) {
            for (std::size_t k = 0; k < value.size(); ++k) {
                VKFACE_ASSIGN(OscTarget t, parseTarget(value[k], fmt::format("{}[{}]", where, k)));
                targets.push_back(std::move(t));
            }
        } else {
            VKFACE_ASSIGN(OscTarget t, parseTarget(value, where));
            targets.push_back(std::move(t));
        }
        base.shapes[*index] = std::move(targets);
    }
    return base;
}

Result<OscMapping> loadOscMapping(const std::filesystem::path& path, OscMapping base) {
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot open the OSC mapping file {}", path.string()));
    }
    std::stringstream text;
    text << in.rdbuf();
    return parseOscMapping(text.str(), path.string(), std::move(base));
}

std::string describeOscMapping(const OscMapping& mapping, std::string_view title) {
    std::string out = fmt::format("{}: {} addresses\n", title, mapping.addressCount());
    std::vector<std::string_view> unsent;
    const auto rigShapes = rig::shapes();
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        if (mapping.shapes[i].empty()) {
            unsent.push_back(rigShapes[i].name);
            continue;
        }
        std::string targets;
        for (const OscTarget& t : mapping.shapes[i]) {
            targets += (targets.empty() ? "" : "  ") + t.address;
            if (t.scale != 1.0f || t.offset != 0.0f) {
                targets += fmt::format(" ({:g} * w + {:g})", t.scale, t.offset);
            }
        }
        out += fmt::format("  {:<20} {}\n", rigShapes[i].name, targets);
    }
    out += fmt::format("  not sent ({}):", unsent.size());
    for (std::string_view name : unsent) {
        out += fmt::format(" {}", name);
    }
    out += "\n";
    return out;
}

} // namespace vkface::stream
