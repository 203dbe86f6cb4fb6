#include "align/labels.hpp"

#include "core/files.hpp"
#include "rig/rig.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csv.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <optional>
#include <sstream>

namespace vkface::align {

namespace {

struct CsvRows {
    std::vector<std::vector<std::string>> rows;
    std::vector<std::string> current;
};

void onField(void* field, std::size_t length, void* data) {
    static_cast<CsvRows*>(data)->current.emplace_back(static_cast<const char*>(field), length);
}

void onRow(int, void* data) {
    auto* rows = static_cast<CsvRows*>(data);
    rows->rows.push_back(std::move(rows->current));
    rows->current.clear();
}

// Rows of fields, by libcsv (RFC 4180: quoted fields, CRLF; spaces around unquoted fields trimmed).
Result<std::vector<std::vector<std::string>>> splitCsv(std::string_view text, std::string_view source) {
    csv_parser parser;
    if (csv_init(&parser, CSV_STRICT | CSV_STRICT_FINI) != 0) {
        return makeError(fmt::format("{}: out of memory", source));
    }
    CsvRows rows;
    const bool parsed = csv_parse(&parser, text.data(), text.size(), onField, onRow, &rows) == text.size() &&
                        csv_fini(&parser, onField, onRow, &rows) == 0;
    const int error = csv_error(&parser);
    csv_free(&parser);
    if (!parsed) {
        return makeError(
            fmt::format("{}: not a valid CSV file after row {}: {}", source, rows.rows.size(), csv_strerror(error)));
    }
    return std::move(rows.rows);
}

template <class T>
bool parseNumber(std::string_view text, T& value) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc() && end == text.data() + text.size();
}

constexpr std::size_t kNone = static_cast<std::size_t>(-1);

} // namespace

Result<LabelTable> parseLabels(std::string_view text, std::string_view source) {
    VKFACE_ASSIGN(const std::vector<std::vector<std::string>> rows, splitCsv(text, source));
    if (rows.empty()) {
        return makeError(
            fmt::format("{}: empty label file; expected the header frame,time,<blendshapes>,neutral", source));
    }

    const std::vector<std::string>& header = rows[0];
    std::size_t frameColumn = kNone, timeColumn = kNone, neutralColumn = kNone;
    std::vector<std::pair<std::size_t, std::size_t>> shapeColumns; // (rig index, file column)
    for (std::size_t c = 0; c < header.size(); ++c) {
        const std::string_view name = header[c];
        std::size_t* fixed = name == "frame"     ? &frameColumn
                             : name == "time"    ? &timeColumn
                             : name == "neutral" ? &neutralColumn
                                                 : nullptr;
        const std::optional<std::size_t> shape = fixed ? std::nullopt : rig::indexOf(name);
        const bool repeated = fixed ? *fixed != kNone
                                    : shape && std::any_of(shapeColumns.begin(), shapeColumns.end(),
                                                           [&](const auto& s) { return s.first == *shape; });
        if (repeated) {
            return makeError(fmt::format("{}: column '{}' appears twice in the header", source, name));
        }
        if (fixed) {
            *fixed = c;
        } else if (shape) {
            shapeColumns.emplace_back(*shape, c);
        } else {
            return makeError(fmt::format("{}: unknown column '{}': columns are frame, time, neutral and the rig's "
                                         "blendshape names (vkface rig lists them)",
                                         source, name));
        }
    }
    if (frameColumn == kNone || timeColumn == kNone || neutralColumn == kNone || shapeColumns.empty()) {
        return makeError(fmt::format("{}: the header needs frame, time, neutral and at least one blendshape column "
                                     "(got '{}')",
                                     source, fmt::join(header, ",")));
    }
    std::sort(shapeColumns.begin(), shapeColumns.end());

    LabelTable t;
    for (const auto& s : shapeColumns) {
        t.shapes.push_back(s.first);
    }
    const auto shapeName = [](std::size_t index) { return rig::shapes()[index].name; };
    for (std::size_t l = 1; l < rows.size(); ++l) {
        const std::vector<std::string>& fields = rows[l];
        const std::size_t rowNumber = l + 1;
        if (fields.size() != header.size()) {
            return makeError(fmt::format("{}: row {} has {} fields; the header has {}", source, rowNumber,
                                         fields.size(), header.size()));
        }
        long frame = 0;
        double time = 0;
        float neutral = 0;
        if (!parseNumber(fields[frameColumn], frame)) {
            return makeError(
                fmt::format("{}: row {}: frame '{}' is not an integer", source, rowNumber, fields[frameColumn]));
        }
        if (!parseNumber(fields[timeColumn], time) || !std::isfinite(time) || time < 0) {
            return makeError(fmt::format("{}: row {}: time '{}' is not a number of seconds ≥ 0", source, rowNumber,
                                         fields[timeColumn]));
        }
        if (!t.frames.empty() && (frame <= t.frames.back() || time <= t.times.back())) {
            return makeError(fmt::format("{}: row {}: frames and times must increase (frame {} at {} s follows "
                                         "frame {} at {} s)",
                                         source, rowNumber, frame, time, t.frames.back(), t.times.back()));
        }
        if (!parseNumber(fields[neutralColumn], neutral) || !(neutral >= 0 && neutral <= 1)) {
            return makeError(fmt::format("{}: row {}: neutral '{}' is not a number in [0, 1]", source, rowNumber,
                                         fields[neutralColumn]));
        }
        t.frames.push_back(frame);
        t.times.push_back(time);
        t.neutral.push_back(neutral);
        for (const auto& [shape, column] : shapeColumns) {
            float w = 0;
            if (!parseNumber(fields[column], w) || !(w >= 0 && w <= 1)) {
                return makeError(fmt::format("{}: row {}: {} = '{}' is not a weight in [0, 1]", source, rowNumber,
                                             shapeName(shape), fields[column]));
            }
            t.weights.push_back(w);
        }
    }
    if (t.rows() == 0) {
        return makeError(fmt::format("{}: the label file has a header but no frames", source));
    }
    return t;
}

Result<LabelTable> readLabels(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(fmt::format("cannot read label file {}", path.string()));
    }
    std::stringstream text;
    text << in.rdbuf();
    return parseLabels(text.str(), path.string());
}

std::string formatLabels(const LabelTable& labels) {
    std::string out = "frame,time";
    for (std::size_t shape : labels.shapes) {
        out += ',';
        out += rig::shapes()[shape].name;
    }
    out += ",neutral\n";
    for (std::size_t r = 0; r < labels.rows(); ++r) {
        out += fmt::format("{},{:.6f}", labels.frames[r], labels.times[r]);
        for (std::size_t c = 0; c < labels.shapes.size(); ++c) {
            out += fmt::format(",{:.6f}", labels.weight(r, c));
        }
        out += fmt::format(",{:.6g}\n", labels.neutral[r]);
    }
    return out;
}

Result<void> writeLabels(const std::filesystem::path& path, const LabelTable& labels) {
    if (Result<void> written = replaceFile(path, formatLabels(labels)); !written) {
        return std::move(written).error().context(fmt::format("writing the labels {}", path.string()));
    }
    return {};
}

Result<LabelTable> transferLabels(const LabelTable& reference, const Alignment& alignment,
                                  const TransferOptions& options) {
    if (!(options.fps > 0) || !(options.frameTolerance >= 0) || !(options.referenceFps >= 0)) {
        return makeError(fmt::format("frame rates must be positive (subject {} fps, reference {} fps) and the frame "
                                     "tolerance not negative",
                                     options.fps, options.referenceFps));
    }
    if (reference.rows() < 2) {
        return makeError("the reference labels need at least 2 frames to be interpolated");
    }
    double referenceFps = options.referenceFps;
    if (referenceFps == 0) {
        std::vector<double> steps(reference.rows() - 1);
        for (std::size_t r = 1; r < reference.rows(); ++r) {
            steps[r - 1] = reference.times[r] - reference.times[r - 1];
        }
        std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
        referenceFps = 1.0 / steps[steps.size() / 2];
    }
    const double expected = alignment.referenceDuration * referenceFps;
    const double tolerance = options.frameTolerance;
    const auto rows = static_cast<double>(reference.rows());
    if (std::abs(rows - expected) > tolerance || reference.times.front() * referenceFps > tolerance ||
        reference.times.back() > alignment.referenceDuration + tolerance / referenceFps) {
        return makeError(fmt::format(
            "the reference labels have {} frames from {:.3f} s to {:.3f} s at {:.3g} fps, but the reference audio "
            "lasts {:.3f} s ({:.0f} frames): the labels belong to another take or are cut, or the frame rate is "
            "wrong (--reference-fps)",
            reference.rows(), reference.times.front(), reference.times.back(), referenceFps,
            alignment.referenceDuration, expected));
    }

    const double subjectFrames = alignment.subjectDuration * options.fps;
    std::size_t frames = options.frames;
    if (frames == 0) {
        frames = static_cast<std::size_t>(std::ceil(subjectFrames - 1e-6));
    } else if (std::abs(static_cast<double>(frames) - subjectFrames) > tolerance) {
        return makeError(fmt::format("the subject has {} video frames, but its audio lasts {:.3f} s ({:.0f} frames at "
                                     "{:.3g} fps): check --frames and --fps",
                                     frames, alignment.subjectDuration, subjectFrames, options.fps));
    }

    LabelTable out;
    out.shapes = reference.shapes;
    const std::size_t columns = reference.shapes.size();
    out.weights.resize(frames * columns);
    for (std::size_t k = 0; k < frames; ++k) {
        const double t = static_cast<double>(k) / options.fps;
        const double r = alignment.subjectToReference(t);
        const auto upper = static_cast<std::size_t>(
            std::upper_bound(reference.times.begin(), reference.times.end(), r) - reference.times.begin());
        const std::size_t hi = std::min(upper, reference.rows() - 1);
        const std::size_t lo = upper == 0 ? 0 : upper - 1;
        const double span = reference.times[hi] - reference.times[lo];
        const double f = hi == lo ? 0.0 : std::clamp((r - reference.times[lo]) / span, 0.0, 1.0);
        for (std::size_t c = 0; c < columns; ++c) {
            const double w = (1 - f) * reference.weight(lo, c) + f * reference.weight(hi, c);
            out.weights[k * columns + c] = static_cast<float>(w);
        }
        out.frames.push_back(static_cast<long>(k));
        out.times.push_back(t);
        out.neutral.push_back(reference.neutral[f < 0.5 ? lo : hi]);
    }
    return out;
}

} // namespace vkface::align
