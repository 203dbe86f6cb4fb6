// Short-time Fourier transform magnitudes (FFTW, single precision) over Hann-windowed, overlapping frames.
// Frame f covers samples [f·hop, f·hop + window); its time is the centre of that span. A signal shorter
// than one window has no frames.
#pragma once

#include "align/audio.hpp"
#include "core/result.hpp"

#include <cstddef>
#include <limits>
#include <vector>

namespace vkface::align {

struct StftOptions {
    double windowSeconds = 0.025; // 25 ms, 10 ms hop: the usual frame of speech analysis
    double hopSeconds = 0.010;
    std::size_t fftSize = 0;    // 0: the power of two at or above the window length
    double maxFrequency = 8000; // Hz; bins above it are dropped
};

// The frames of a signal under some options, without their spectra.
struct FrameGrid {
    double sampleRate = 0;
    std::size_t window = 0; // samples
    std::size_t hop = 0;    // samples
    std::size_t fftSize = 0;
    std::size_t bins = 0; // kept: 0 Hz up to the maximum frequency
    std::size_t frames = 0;

    double frameTime(std::size_t frame) const {
        return (static_cast<double>(frame * hop) + 0.5 * static_cast<double>(window)) / sampleRate;
    }
    double hopSeconds() const { return static_cast<double>(hop) / sampleRate; }
};

// Errors name the option that is out of range; `what` ("reference", "subject") starts each message.
Result<FrameGrid> frameGrid(const Audio& audio, const StftOptions& options, const char* what);

// Per frame: the mean power of the Hann-windowed samples, in dB re full scale (a full-scale sine: −3 dB).
std::vector<float> frameEnergyDb(const Audio& audio, const FrameGrid& grid);

struct Spectrogram {
    FrameGrid grid;
    std::size_t firstFrame = 0; // the frames held are [firstFrame, firstFrame + frames)
    std::size_t frames = 0;
    std::vector<float> magnitude; // frames × grid.bins, row-major: |X| of each windowed frame
};

// The magnitudes of frames [firstFrame, firstFrame + count) (clipped to the grid).
Spectrogram computeSpectrogram(const Audio& audio, const FrameGrid& grid, std::size_t firstFrame = 0,
                               std::size_t count = std::numeric_limits<std::size_t>::max());
// The same into caller-owned storage (resized; reused without reallocating when large enough). Returns
// the number of frames written.
std::size_t computeSpectrogramInto(const Audio& audio, const FrameGrid& grid, std::size_t firstFrame, std::size_t count,
                                   std::vector<float>& magnitude);

} // namespace vkface::align
