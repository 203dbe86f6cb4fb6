// The label format: the rig's weights per video frame, as a CSV file with the header
//
//     frame,time,<rig shape names...>,neutral
//
// and one row per frame: its index, its time in seconds from the start of the recording, one weight in
// [0, 1] per named shape, and the neutral flag (1: the face is neutral, 0: expressive; fractions are allowed
// where frames were interpolated). Shape columns may be any subset of the rig (rig.hpp), in any order;
// shapes without a column read as 0. Files are written with the same subset, in rig order. Frames and times
// strictly increase. Parsing is libcsv's (RFC 4180: quoted fields, CRLF, spaces around unquoted fields
// trimmed; blank lines skipped).
//
// The one reader and writer of the format: datasets, alignment, `vkface render --weights` and the face
// model's output all go through it. LabelReader streams rows as they arrive (a pipe, stdin); LabelTable is
// a whole file.
#pragma once

#include "core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <istream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::rig {

struct LabelRow {
    long frame = 0;
    double time = 0;
    std::vector<float> weights; // one per column shape (LabelReader::shapes()), rig order
    float neutral = 0;
};

class LabelReader {
public:
    // Reads and checks the header. `source` names the input in messages ("labels.csv", "stdin").
    static Result<LabelReader> open(std::istream& in, std::string source);
    LabelReader(LabelReader&&) noexcept;
    LabelReader& operator=(LabelReader&&) noexcept;
    ~LabelReader();

    // The next row, checked (field count, numbers, ranges, increasing frames and times); nullopt at the end.
    Result<std::optional<LabelRow>> next();

    // The rig index of each weight column, in rig order.
    const std::vector<std::size_t>& shapes() const;
    // All 57 weights of a row in rig order, 0 for shapes without a column.
    std::vector<float> rigWeights(const LabelRow& row) const;
    // Names of the rig shapes the header has no column for.
    std::vector<std::string> missingShapes() const;

private:
    struct State;
    explicit LabelReader(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

struct LabelTable {
    std::vector<std::size_t> shapes; // rig index of each weight column, in rig order
    std::vector<long> frames;        // strictly increasing
    std::vector<double> times;       // seconds, strictly increasing
    std::vector<float> weights;      // rows × shapes.size(), row-major
    std::vector<float> neutral;

    std::size_t rows() const { return frames.size(); }
    float weight(std::size_t row, std::size_t column) const { return weights[row * shapes.size() + column]; }
    // All 57 weights of a row in rig order, 0 for shapes without a column.
    std::vector<float> rigWeights(std::size_t row) const;
    // A table with every rig shape as a column.
    static LabelTable wholeRig();
    // Appends a row; `weights` holds one per column shape.
    void append(long frame, double time, std::span<const float> weights, float neutral);
};

// The whole text (at least one row). `source` names it in messages ("ref.csv, row 7: jawOpen = ...").
Result<LabelTable> parseLabels(std::string_view text, std::string_view source);
Result<LabelTable> readLabels(const std::filesystem::path& path);

// The header line and one row of a file, each with its newline: for writers that stream rows.
std::string formatLabelHeader(std::span<const std::size_t> shapes);
std::string formatLabelRow(long frame, double time, std::span<const float> weights, float neutral);
std::string formatLabels(const LabelTable& labels);
// Writes to a temporary file beside `path` and renames it, so a failed write leaves no half file.
Result<void> writeLabels(const std::filesystem::path& path, const LabelTable& labels);

} // namespace vkface::rig
