// Carrying a reference performance's labels to a subject along an audio alignment. The labels themselves
// (the dataset label format, frame,time,<shapes>,neutral) are the rig's: rig/labels.hpp reads and writes them;
// their names are brought into this namespace for the alignment's users.
#pragma once

#include "align/aligner.hpp"
#include "core/result.hpp"
#include "rig/labels.hpp"

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::align {

using rig::formatLabels;
using rig::LabelTable;
using rig::parseLabels;
using rig::readLabels;
using rig::writeLabels;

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
