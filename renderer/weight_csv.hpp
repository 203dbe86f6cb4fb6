// Rig weights from the dataset's label format, a CSV with a header line
//
//   frame,time,<rig shape names...>,neutral
//
// one row per frame: the frame number, its time in seconds, one weight per named shape and (optionally) a
// 0/1 flag saying the face is neutral. Shape columns may come in any order and may be a subset of the rig
// (the others are 0); every name must be a rig shape (rig/rig.hpp). The reader works on a stream, so rows
// can arrive while rendering (a pipe from another program, or stdin).
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <istream>
#include <optional>
#include <string>
#include <vector>

namespace vkface::renderer {

struct WeightFrame {
    std::int64_t frame = 0;
    double time = 0.0;
    std::vector<float> weights; // rig order, all 57
    bool neutral = false;
};

class WeightCsvReader {
public:
    // Reads and checks the header line. `what` names the source in messages ("labels.csv", "stdin").
    static Result<WeightCsvReader> open(std::istream& in, std::string what);

    // The next row; nullopt at the end of the stream.
    Result<std::optional<WeightFrame>> next();

    // Rig shapes the header has no column for.
    const std::vector<std::string>& missingShapes() const { return missing_; }

private:
    std::istream* in_ = nullptr;
    std::string what_;
    std::size_t line_ = 1;
    std::vector<int> columnShape_; // per column: rig index, or −1 frame, −2 time, −3 neutral
    std::vector<std::string> missing_;
};

// The whole file.
Result<std::vector<WeightFrame>> readWeightCsv(const std::string& path);

} // namespace vkface::renderer
