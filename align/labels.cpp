#include "align/labels.hpp"

#include "rig/rig.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace vkface::align {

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
