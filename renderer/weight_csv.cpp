#include "renderer/weight_csv.hpp"

#include "rig/rig.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace vkface::renderer {

namespace {

constexpr int kFrame = -1, kTime = -2, kNeutral = -3;

std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out(1);
    for (char c : line) {
        if (c == ',') {
            out.emplace_back();
        } else if (c != '\r') {
            out.back() += c;
        }
    }
    for (std::string& s : out) {
        const std::size_t a = s.find_first_not_of(" \t");
        const std::size_t b = s.find_last_not_of(" \t");
        s = a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    }
    return out;
}

bool parseNumber(const std::string& text, double& out) {
    if (text.empty()) {
        return false;
    }
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return end == text.c_str() + text.size() && std::isfinite(out);
}

} // namespace

Result<WeightCsvReader> WeightCsvReader::open(std::istream& in, std::string what) {
    WeightCsvReader r;
    r.in_ = &in;
    r.what_ = std::move(what);
    std::string header;
    if (!std::getline(in, header)) {
        return makeError(
            fmt::format("{} is empty: expected a header line 'frame,time,<rig shape names...>,neutral'", r.what_));
    }
    const std::vector<std::string> names = splitCsv(header);
    if (names.size() < 3 || names[0] != "frame" || names[1] != "time") {
        return makeError(fmt::format("{}: the header must start with 'frame,time,' followed by rig shape names "
                                     "(found '{}')",
                                     r.what_, header.substr(0, 60)));
    }
    std::vector<bool> seen(rig::kShapeCount, false);
    for (std::size_t c = 0; c < names.size(); ++c) {
        if (c < 2) {
            r.columnShape_.push_back(c == 0 ? kFrame : kTime);
            continue;
        }
        if (names[c] == "neutral") {
            r.columnShape_.push_back(kNeutral);
            continue;
        }
        const std::optional<std::size_t> shape = rig::indexOf(names[c]);
        if (!shape) {
            return makeError(fmt::format("{}: column {} is '{}', which is not a rig shape (`vkface render "
                                         "--list-shapes` lists them)",
                                         r.what_, c + 1, names[c]));
        }
        if (seen[*shape]) {
            return makeError(fmt::format("{}: the shape '{}' has two columns", r.what_, names[c]));
        }
        seen[*shape] = true;
        r.columnShape_.push_back(static_cast<int>(*shape));
    }
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        if (!seen[s]) {
            r.missing_.emplace_back(rig::shapes()[s].name);
        }
    }
    return r;
}

Result<std::optional<WeightFrame>> WeightCsvReader::next() {
    std::string line;
    while (std::getline(*in_, line)) {
        ++line_;
        if (line.find_first_not_of(" \t\r") == std::string::npos) {
            continue;
        }
        const std::vector<std::string> cells = splitCsv(line);
        if (cells.size() != columnShape_.size()) {
            return makeError(fmt::format("{}, line {}: {} values, but the header has {} columns", what_, line_,
                                         cells.size(), columnShape_.size()));
        }
        WeightFrame f;
        f.weights.assign(rig::kShapeCount, 0.0f);
        for (std::size_t c = 0; c < cells.size(); ++c) {
            double v = 0;
            if (!parseNumber(cells[c], v)) {
                return makeError(
                    fmt::format("{}, line {}, column {}: '{}' is not a number", what_, line_, c + 1, cells[c]));
            }
            // A frame number must fit an int64 exactly and a weight a float: converting a larger number is
            // undefined behaviour, not merely a wrong value.
            const bool fits = columnShape_[c] == kFrame ? std::abs(v) <= 9007199254740992.0 // 2^53
                                                        : columnShape_[c] == kTime || std::abs(v) <= 3.4e38;
            if (!fits) {
                return makeError(
                    fmt::format("{}, line {}, column {}: {} is out of range", what_, line_, c + 1, cells[c]));
            }
            switch (columnShape_[c]) {
            case kFrame:
                f.frame = static_cast<std::int64_t>(v);
                break;
            case kTime:
                f.time = v;
                break;
            case kNeutral:
                f.neutral = v != 0.0;
                break;
            default:
                f.weights[static_cast<std::size_t>(columnShape_[c])] = static_cast<float>(v);
                break;
            }
        }
        return std::optional<WeightFrame>(std::move(f));
    }
    if (in_->bad()) {
        return makeError(fmt::format("{}: reading failed after line {}", what_, line_));
    }
    return std::optional<WeightFrame>();
}

Result<std::vector<WeightFrame>> readWeightCsv(const std::string& path) {
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot open the weights file {} (does it exist, and may it be read?)", path));
    }
    VKFACE_ASSIGN(WeightCsvReader reader, WeightCsvReader::open(in, path));
    std::vector<WeightFrame> frames;
    while (true) {
        VKFACE_ASSIGN(std::optional<WeightFrame> f, reader.next());
        if (!f) {
            break;
        }
        frames.push_back(std::move(*f));
    }
    return frames;
}

} // namespace vkface::renderer
