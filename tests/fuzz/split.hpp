// Splits a fuzz input at kPartSeparator (tests/fuzz/targets.hpp) into at most `count` parts; the last part
// keeps any further separators.
#pragma once

#include "tests/fuzz/targets.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

namespace vkface::fuzz {

inline std::vector<Bytes> splitParts(Bytes data, std::size_t count) {
    std::vector<Bytes> parts;
    const auto* sep = reinterpret_cast<const std::uint8_t*>(kPartSeparator);
    const std::size_t sepSize = std::strlen(kPartSeparator);
    while (parts.size() + 1 < count) {
        const auto at = std::search(data.begin(), data.end(), sep, sep + sepSize);
        if (at == data.end()) {
            break;
        }
        const auto offset = static_cast<std::size_t>(at - data.begin());
        parts.push_back(data.first(offset));
        data = data.subspan(offset + sepSize);
    }
    parts.push_back(data);
    return parts;
}

} // namespace vkface::fuzz
