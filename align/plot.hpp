// A picture of one alignment for a person to check: the local cost matrix over the aligned speech with the
// DTW path drawn on it (reference time up, subject time across), and beneath it the reference's most
// active blendshape curves next to the same curves transferred to the subject, on one time axis.
#pragma once

#include "align/aligner.hpp"
#include "align/labels.hpp"
#include "core/result.hpp"

#include <filesystem>
#include <string>

namespace vkface::align {

struct PlotOptions {
    std::string title;
    std::size_t curves = 3; // blendshape curves drawn (the ones that vary most in the reference)
};

// Needs an alignment made with AlignOptions::previewSize > 0. The label tables may be null (matrix only).
Result<void> writeAlignmentPlot(const std::filesystem::path& png, const Alignment& alignment,
                                const LabelTable* reference, const LabelTable* transferred, const PlotOptions& options);

} // namespace vkface::align
