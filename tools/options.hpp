// Checks of command-line values that CLI11's own validators let through: CLI::Range passes NaN (every
// comparison with it is false), and a negative count given to an unsigned option wraps to a huge one. A value
// outside its documented range is refused with the flag's name and the range.
#pragma once

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <system_error>

namespace vkface::tools {

// A finite number within [lo, hi].
inline CLI::Validator finiteIn(double lo, double hi) {
    return CLI::Validator(
        [lo, hi](std::string& text) -> std::string {
            double v = 0;
            if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || v < lo || v > hi) {
                return fmt::format("{} is not a number within [{}, {}]", text, lo, hi);
            }
            return {};
        },
        fmt::format("in [{}, {}]", lo, hi));
}

// A whole number within [lo, hi] (no sign tricks: "-1" is refused for a count, not wrapped).
inline CLI::Validator countIn(long long lo, long long hi) {
    return CLI::Validator(
        [lo, hi](std::string& text) -> std::string {
            long long v = 0;
            if (!CLI::detail::lexical_cast(text, v) || v < lo || v > hi) {
                return fmt::format("{} is not a whole number within [{}, {}]", text, lo, hi);
            }
            return {};
        },
        fmt::format("in [{}, {}]", lo, hi));
}

// An output path whose folder exists: every command refuses a missing folder the same way, before any work,
// naming the path (it does not create folders a typo may have named).
inline CLI::Validator outputPath() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            if (text.empty()) {
                return "an empty path";
            }
            const std::filesystem::path parent = std::filesystem::path(text).parent_path();
            std::error_code ec;
            if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
                return fmt::format("{}: the folder {} does not exist (create it first)", text, parent.string());
            }
            return {};
        },
        "PATH");
}

} // namespace vkface::tools
