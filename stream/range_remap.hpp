// The per-shape range remap (what users of other trackers call calibration): from a small JSON file,
//   { "jawOpen": [0.05, 0.7], "mouthSmileLeft": [0.1, 0.9] }
// each named shape's weight w becomes (w - in_min) / (in_max - in_min), clamped to [0, 1]; other shapes pass
// through unchanged. An error names the file and the field that is wrong.
#pragma once

#include "core/result.hpp"
#include "rig/rig.hpp"

#include <array>
#include <filesystem>
#include <optional>
#include <span>
#include <string_view>

namespace vkface::stream {

struct RemapRange {
    float inMin = 0.0f, inMax = 1.0f;
};

class RangeRemap {
public:
    static Result<RangeRemap> load(const std::filesystem::path& path);
    static Result<RangeRemap> parse(std::string_view json, std::string_view source);

    void apply(std::span<float, rig::kShapeCount> weights) const;
    float apply(std::size_t shape, float w) const;

    const std::optional<RemapRange>& range(std::size_t shape) const { return ranges_[shape]; }

private:
    std::array<std::optional<RemapRange>, rig::kShapeCount> ranges_{};
};

} // namespace vkface::stream
