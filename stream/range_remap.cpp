#include "stream/range_remap.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace vkface::stream {

using nlohmann::json;

Result<RangeRemap> RangeRemap::parse(std::string_view text, std::string_view source) {
    json root;
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
        return makeError(fmt::format("{}: not valid JSON (at byte {}): {}", source, e.byte, e.what()));
    }
    if (!root.is_object()) {
        return makeError(fmt::format("{}: expected a JSON object from rig shape names to [in_min, in_max], such as "
                                     "{{\"jawOpen\": [0.05, 0.7]}}",
                                     source));
    }
    RangeRemap remap;
    for (const auto& [name, value] : root.items()) {
        const std::optional<std::size_t> index = rig::indexOf(name);
        if (!index) {
            return makeError(
                fmt::format("{}: \"{}\" is not a rig shape (`vkface osc --list` shows them)", source, name));
        }
        const bool pair = value.is_array() && value.size() == 2 && value[0].is_number() && value[1].is_number();
        const double lo = pair ? value[0].get<double>() : 0.0, hi = pair ? value[1].get<double>() : 0.0;
        if (!pair || !std::isfinite(lo) || !std::isfinite(hi)) {
            return makeError(
                fmt::format("{}: \"{}\": expected [in_min, in_max], two numbers, got {}", source, name, value.dump()));
        }
        if (!(lo < hi)) {
            return makeError(
                fmt::format("{}: \"{}\": in_min must be below in_max, got [{}, {}]", source, name, lo, hi));
        }
        remap.ranges_[*index] = RemapRange{static_cast<float>(lo), static_cast<float>(hi)};
    }
    return remap;
}

Result<RangeRemap> RangeRemap::load(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot open the range remap file {}", path.string()));
    }
    std::stringstream text;
    text << in.rdbuf();
    return parse(text.str(), path.string());
}

float RangeRemap::apply(std::size_t shape, float w) const {
    VKFACE_CHECK(shape < rig::kShapeCount);
    const std::optional<RemapRange>& r = ranges_[shape];
    if (!r) {
        return w;
    }
    const float mapped = (w - r->inMin) / (r->inMax - r->inMin);
    return std::isnan(mapped) ? 0.0f : std::clamp(mapped, 0.0f, 1.0f);
}

void RangeRemap::apply(std::span<float, rig::kShapeCount> weights) const {
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        weights[i] = apply(i, weights[i]);
    }
}

} // namespace vkface::stream
