// Per-video-frame blendshape labels: the dataset label format, shared by aligned recordings and synthetic
// renders. A CSV file with the header
//     frame,time,<blendshape>,...,neutral
// and one row per video frame: its index, its time in seconds from the start of the recording, one weight
// in [0, 1] per blendshape, and the neutral flag (1: the face is neutral, 0: expressive; fractions are
// allowed where frames were interpolated). The blendshape columns may be any subset of the rig's names
// (rig/rig.hpp), in any order; files are written with the same subset, in rig order.
#pragma once

#include "align/aligner.hpp"
#include "core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::align {

struct LabelTable {
    std::vector<std::size_t> shapes; // rig index of each weight column, in rig order
    std::vector<long> frames;        // strictly increasing
    std::vector<double> times;       // seconds, strictly increasing
    std::vector<float> weights;      // rows × shapes.size(), row-major
    std::vector<float> neutral;

    std::size_t rows() const { return frames.size(); }
    float weight(std::size_t row, std::size_t column) const { return weights[row * shapes.size() + column]; }
};

// `source` names the file in messages ("ref.csv: line 7, column jawOpen: ...").
Result<LabelTable> parseLabels(std::string_view text, std::string_view source);
Result<LabelTable> readLabels(const std::filesystem::path& path);
std::string formatLabels(const LabelTable& labels);
// Writes to a temporary file beside `path` and renames it, so a failed write leaves no half file.
Result<void> writeLabels(const std::filesystem::path& path, const LabelTable& labels);

struct TransferOptions {
    double fps = 30;           // the subject's video frame rate
    std::size_t frames = 0;    // subject video frames; 0: every frame time within the subject audio
    double frameTolerance = 2; // frames the reference labels may differ from its audio's length
    double referenceFps = 0;   // 0: from the reference labels' times
};

// The reference's labels carried to the subject's frame times: subject time t reads the reference at
// alignment.subjectToReference(t), weights interpolated linearly between the two nearest reference frames,
// the neutral flag taken from the nearest one. Errors when the reference labels do not span the reference
// audio (a wrong frame count, or a wrong frame rate).
Result<LabelTable> transferLabels(const LabelTable& reference, const Alignment& alignment,
                                  const TransferOptions& options);

} // namespace vkface::align
