#include "rig/labels.hpp"

#include "core/check.hpp"
#include "core/files.hpp"
#include "rig/rig.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csv.h>
#include <deque>
#include <fmt/format.h>
#include <fstream>
#include <sstream>

namespace vkface::rig {

namespace {

constexpr std::size_t kNone = static_cast<std::size_t>(-1);

template <class T>
bool parseNumber(std::string_view text, T& value) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return !text.empty() && error == std::errc() && end == text.data() + text.size();
}

// A CSV record and the line of the input it ended on.
struct CsvRecord {
    std::vector<std::string> fields;
    std::size_t line = 0;
};

} // namespace

struct LabelReader::State {
    std::istream* in = nullptr;
    std::string source;
    csv_parser parser{};
    bool parserReady = false;
    bool finished = false;
    std::size_t line = 0; // lines read so far
    std::vector<std::string> current;
    std::deque<CsvRecord> records;

    std::size_t columns = 0;
    std::size_t frameColumn = kNone, timeColumn = kNone, neutralColumn = kNone;
    std::vector<std::size_t> shapes;             // rig order
    std::vector<std::size_t> shapeColumns;       // the file column of each of `shapes`
    std::optional<std::pair<long, double>> last; // the previous row's frame and time

    ~State() {
        if (parserReady) {
            csv_free(&parser);
        }
    }

    static void onField(void* field, std::size_t length, void* data) {
        static_cast<State*>(data)->current.emplace_back(static_cast<const char*>(field), length);
    }
    static void onRow(int, void* data) {
        auto* s = static_cast<State*>(data);
        s->records.push_back({std::move(s->current), s->line});
        s->current.clear();
    }

    // The next CSV record, reading lines as needed; nullopt at the end of the input.
    Result<std::optional<CsvRecord>> record() {
        while (records.empty() && !finished) {
            std::string text;
            if (std::getline(*in, text)) {
                ++line;
                text += '\n';
                if (csv_parse(&parser, text.data(), text.size(), onField, onRow, this) != text.size()) {
                    return makeError(fmt::format("{}, line {}: not a valid CSV file: {}", source, line,
                                                 csv_strerror(csv_error(&parser))));
                }
                continue;
            }
            if (in->bad()) {
                return makeError(fmt::format("{}: reading failed after line {}", source, line));
            }
            finished = true;
            if (csv_fini(&parser, onField, onRow, this) != 0) {
                return makeError(fmt::format("{}, line {}: not a valid CSV file (it ends inside a quoted field?): {}",
                                             source, line, csv_strerror(csv_error(&parser))));
            }
        }
        if (records.empty()) {
            return std::optional<CsvRecord>();
        }
        CsvRecord r = std::move(records.front());
        records.pop_front();
        return std::optional<CsvRecord>(std::move(r));
    }

    Result<void> readHeader() {
        VKFACE_ASSIGN(std::optional<CsvRecord> header, record());
        if (!header) {
            return makeError(
                fmt::format("{} is empty: expected the header frame,time,<rig shape names...>,neutral", source));
        }
        const std::vector<std::string>& names = header->fields;
        std::vector<std::pair<std::size_t, std::size_t>> columnsOfShapes; // (rig index, file column)
        for (std::size_t c = 0; c < names.size(); ++c) {
            const std::string_view name = names[c];
            std::size_t* fixed = name == "frame"     ? &frameColumn
                                 : name == "time"    ? &timeColumn
                                 : name == "neutral" ? &neutralColumn
                                                     : nullptr;
            const std::optional<std::size_t> shape = fixed ? std::nullopt : indexOf(name);
            const bool repeated = fixed ? *fixed != kNone
                                        : shape && std::any_of(columnsOfShapes.begin(), columnsOfShapes.end(),
                                                               [&](const auto& s) { return s.first == *shape; });
            if (repeated) {
                return makeError(fmt::format("{}: column '{}' appears twice in the header", source, name));
            }
            if (fixed) {
                *fixed = c;
            } else if (shape) {
                columnsOfShapes.emplace_back(*shape, c);
            } else {
                return makeError(fmt::format("{}: column {} is '{}', which is not frame, time, neutral or a rig shape "
                                             "(`vkface render --list-shapes` lists them)",
                                             source, c + 1, name));
            }
        }
        if (frameColumn == kNone || timeColumn == kNone || neutralColumn == kNone || columnsOfShapes.empty()) {
            std::string got;
            for (const std::string& n : names) {
                got += (got.empty() ? "" : ",") + n;
            }
            return makeError(fmt::format("{}: the header needs frame, time, neutral and at least one rig shape column "
                                         "(got '{}')",
                                         source, got.substr(0, 80)));
        }
        std::sort(columnsOfShapes.begin(), columnsOfShapes.end());
        for (const auto& [shape, column] : columnsOfShapes) {
            shapes.push_back(shape);
            shapeColumns.push_back(column);
        }
        columns = names.size();
        return {};
    }

    Result<std::optional<LabelRow>> row() {
        VKFACE_ASSIGN(std::optional<CsvRecord> r, record());
        if (!r) {
            return std::optional<LabelRow>();
        }
        const std::vector<std::string>& fields = r->fields;
        const std::string where = fmt::format("{}, line {}", source, r->line);
        if (fields.size() != columns) {
            return makeError(
                fmt::format("{}: {} fields, but the header has {} columns", where, fields.size(), columns));
        }
        LabelRow out;
        if (!parseNumber(fields[frameColumn], out.frame) || out.frame < 0) {
            return makeError(fmt::format("{}: frame '{}' is not an integer ≥ 0", where, fields[frameColumn]));
        }
        if (!parseNumber(fields[timeColumn], out.time) || !std::isfinite(out.time) || out.time < 0) {
            return makeError(fmt::format("{}: time '{}' is not a number of seconds ≥ 0", where, fields[timeColumn]));
        }
        if (last && (out.frame <= last->first || out.time <= last->second)) {
            return makeError(fmt::format("{}: frames and times must increase (frame {} at {} s follows frame {} at "
                                         "{} s)",
                                         where, out.frame, out.time, last->first, last->second));
        }
        if (!parseNumber(fields[neutralColumn], out.neutral) || !(out.neutral >= 0 && out.neutral <= 1)) {
            return makeError(fmt::format("{}: neutral '{}' is not a number in [0, 1]", where, fields[neutralColumn]));
        }
        out.weights.resize(shapes.size());
        for (std::size_t s = 0; s < shapes.size(); ++s) {
            const std::string& text = fields[shapeColumns[s]];
            if (!parseNumber(text, out.weights[s]) || !(out.weights[s] >= 0 && out.weights[s] <= 1)) {
                return makeError(
                    fmt::format("{}: {} = '{}' is not a weight in [0, 1]", where, rig::shapes()[shapes[s]].name, text));
            }
        }
        last = {out.frame, out.time};
        return std::optional<LabelRow>(std::move(out));
    }
};

LabelReader::LabelReader(std::unique_ptr<State> state)
    : state_(std::move(state)) {}
LabelReader::LabelReader(LabelReader&&) noexcept = default;
LabelReader& LabelReader::operator=(LabelReader&&) noexcept = default;
LabelReader::~LabelReader() = default;

Result<LabelReader> LabelReader::open(std::istream& in, std::string source) {
    auto state = std::make_unique<State>();
    state->in = &in;
    state->source = std::move(source);
    if (csv_init(&state->parser, CSV_STRICT | CSV_STRICT_FINI) != 0) {
        return makeError(fmt::format("{}: out of memory", state->source));
    }
    state->parserReady = true;
    VKFACE_TRY(state->readHeader());
    return LabelReader(std::move(state));
}

Result<std::optional<LabelRow>> LabelReader::next() {
    return state_->row();
}

const std::vector<std::size_t>& LabelReader::shapes() const {
    return state_->shapes;
}

std::vector<float> LabelReader::rigWeights(const LabelRow& row) const {
    std::vector<float> all(kShapeCount, 0.0f);
    for (std::size_t s = 0; s < state_->shapes.size(); ++s) {
        all[state_->shapes[s]] = row.weights[s];
    }
    return all;
}

std::vector<std::string> LabelReader::missingShapes() const {
    std::vector<std::string> missing;
    for (std::size_t s = 0; s < kShapeCount; ++s) {
        if (!std::binary_search(state_->shapes.begin(), state_->shapes.end(), s)) {
            missing.emplace_back(rig::shapes()[s].name);
        }
    }
    return missing;
}

std::vector<float> LabelTable::rigWeights(std::size_t row) const {
    std::vector<float> all(kShapeCount, 0.0f);
    for (std::size_t c = 0; c < shapes.size(); ++c) {
        all[shapes[c]] = weight(row, c);
    }
    return all;
}

LabelTable LabelTable::wholeRig() {
    LabelTable t;
    for (std::size_t s = 0; s < kShapeCount; ++s) {
        t.shapes.push_back(s);
    }
    return t;
}

void LabelTable::append(long frame, double time, std::span<const float> rowWeights, float rowNeutral) {
    VKFACE_CHECK(rowWeights.size() == shapes.size());
    frames.push_back(frame);
    times.push_back(time);
    weights.insert(weights.end(), rowWeights.begin(), rowWeights.end());
    neutral.push_back(rowNeutral);
}

Result<LabelTable> parseLabels(std::string_view text, std::string_view source) {
    std::istringstream in{std::string(text)};
    VKFACE_ASSIGN(LabelReader reader, LabelReader::open(in, std::string(source)));
    LabelTable t;
    t.shapes = reader.shapes();
    while (true) {
        VKFACE_ASSIGN(std::optional<LabelRow> row, reader.next());
        if (!row) {
            break;
        }
        t.append(row->frame, row->time, row->weights, row->neutral);
    }
    if (t.rows() == 0) {
        return makeError(fmt::format("{}: the label file has a header but no frames", source));
    }
    return t;
}

Result<LabelTable> readLabels(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(
            fmt::format("cannot read the label file {} (does it exist, and may it be read?)", path.string()));
    }
    std::stringstream text;
    text << in.rdbuf();
    if (in.bad()) {
        return makeError(fmt::format("reading the label file {} failed", path.string()));
    }
    return parseLabels(text.str(), path.string());
}

std::string formatLabelHeader(std::span<const std::size_t> shapeColumns) {
    std::string out = "frame,time";
    for (std::size_t shape : shapeColumns) {
        out += ',';
        out += shapes()[shape].name;
    }
    out += ",neutral\n";
    return out;
}

std::string formatLabelRow(long frame, double time, std::span<const float> rowWeights, float rowNeutral) {
    std::string out = fmt::format("{},{:.6f}", frame, time);
    for (float w : rowWeights) {
        out += fmt::format(",{:.6f}", w);
    }
    out += fmt::format(",{:.6g}\n", rowNeutral);
    return out;
}

std::string formatLabels(const LabelTable& labels) {
    std::string out = formatLabelHeader(labels.shapes);
    const std::size_t columns = labels.shapes.size();
    for (std::size_t r = 0; r < labels.rows(); ++r) {
        out += formatLabelRow(labels.frames[r], labels.times[r],
                              std::span<const float>(labels.weights).subspan(r * columns, columns), labels.neutral[r]);
    }
    return out;
}

Result<void> writeLabels(const std::filesystem::path& path, const LabelTable& labels) {
    if (Result<void> written = replaceFile(path, formatLabels(labels)); !written) {
        return std::move(written).error().context(fmt::format("writing the labels {}", path.string()));
    }
    return {};
}

} // namespace vkface::rig
