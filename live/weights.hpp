// One record of the weights as every sink receives it, made for each frame either camera's step ran
// (weight_output.hpp): the rig's 57 weights (after the output controls: smoothing and range remap), the
// neutral flag from the gate, and the times the latency figures are measured from.
#pragma once

#include "core/result.hpp"
#include "rig/rig.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace vkface::live {

using RigWeights = std::array<float, rig::kShapeCount>;

// Which camera's step made a record: the part of the weights it brought (mouth: shapes 0..49 and the flag; eye:
// 50..56).
enum class WeightPart { Mouth, Eye };

struct WeightRecord {
    std::uint64_t frame = 0; // records before this one
    WeightPart part = WeightPart::Mouth;
    double time = 0;            // seconds from the first frame run to the newest capture time the record carries
    std::int64_t arrivalNs = 0; // when the frame that made it reached the pipeline
    RigWeights weights{};
    bool neutral = false; // the gate says the mouth is neutral: sigmoid(alpha (psi_N + beta)) < 0.5
};

// The labels CSV (frame,time,<rig shapes>,neutral; README "Conventions"), written as rows arrive into a
// file beside `path` that replaces it when closed, so an interrupted run leaves no half file under the name.
// Every weights CSV that `vkface run` writes goes through here, so pointing this at the project's one labels
// writer changes them all.
class WeightCsvWriter {
public:
    static Result<std::unique_ptr<WeightCsvWriter>> create(const std::filesystem::path& path);
    ~WeightCsvWriter();
    Result<void> write(const WeightRecord& record);
    // Flushes and renames the file into place.
    Result<void> close();
    std::uint64_t rows() const { return rows_; }

private:
    struct State;
    WeightCsvWriter() = default;
    std::unique_ptr<State> state_;
    std::uint64_t rows_ = 0;
};

// The header line and one row of that format, without line ends.
std::string weightCsvHeader();
std::string weightCsvRow(const WeightRecord& record);

} // namespace vkface::live
