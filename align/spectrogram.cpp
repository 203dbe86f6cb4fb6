#include "align/spectrogram.hpp"

#include <fftw3.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <mutex>
#include <numbers>

namespace vkface::align {

namespace {

// FFTW's planner is not thread-safe; execution of a finished plan is.
std::mutex& plannerMutex() {
    static std::mutex mutex;
    return mutex;
}

struct FftwFree {
    void operator()(void* p) const { fftwf_free(p); }
};
struct PlanDestroy {
    void operator()(fftwf_plan_s* plan) const {
        std::lock_guard lock(plannerMutex());
        fftwf_destroy_plan(plan);
    }
};

std::vector<float> hann(std::size_t n) {
    std::vector<float> w(n);
    for (std::size_t i = 0; i < n; ++i) {
        w[i] = static_cast<float>(
            0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n)));
    }
    return w;
}

} // namespace

Result<FrameGrid> frameGrid(const Audio& audio, const StftOptions& options, const char* what) {
    if (!(options.windowSeconds > 0) || !(options.hopSeconds > 0)) {
        return makeError(fmt::format("{}: STFT window ({} s) and hop ({} s) must be positive", what,
                                     options.windowSeconds, options.hopSeconds));
    }
    FrameGrid g;
    g.sampleRate = audio.sampleRate;
    g.window = static_cast<std::size_t>(std::lround(options.windowSeconds * audio.sampleRate));
    g.hop = static_cast<std::size_t>(std::lround(options.hopSeconds * audio.sampleRate));
    if (g.window < 16 || g.hop < 1) {
        return makeError(fmt::format("{}: an STFT window of {} s at {} Hz is {} samples; use at least 16", what,
                                     options.windowSeconds, audio.sampleRate, g.window));
    }
    g.fftSize = options.fftSize == 0 ? std::bit_ceil(g.window) : options.fftSize;
    if (g.fftSize < g.window) {
        return makeError(fmt::format("{}: FFT size {} is shorter than the window ({} samples); use at least {}", what,
                                     g.fftSize, g.window, std::bit_ceil(g.window)));
    }
    const double binHz = audio.sampleRate / static_cast<double>(g.fftSize);
    g.bins = std::min(g.fftSize / 2 + 1, static_cast<std::size_t>(std::floor(options.maxFrequency / binHz)) + 1);
    if (!(options.maxFrequency > 0) || g.bins < 2) {
        return makeError(
            fmt::format("{}: maximum frequency {} Hz keeps fewer than 2 FFT bins", what, options.maxFrequency));
    }
    g.frames = audio.samples.size() < g.window ? 0 : 1 + (audio.samples.size() - g.window) / g.hop;
    return g;
}

std::vector<float> frameEnergyDb(const Audio& audio, const FrameGrid& grid) {
    const std::vector<float> w = hann(grid.window);
    double windowPower = 0;
    for (float v : w) {
        windowPower += static_cast<double>(v) * v;
    }
    std::vector<float> energy(grid.frames);
    for (std::size_t f = 0; f < grid.frames; ++f) {
        const float* x = audio.samples.data() + f * grid.hop;
        float power = 0;
        for (std::size_t i = 0; i < grid.window; ++i) {
            const float v = x[i] * w[i];
            power += v * v;
        }
        energy[f] = static_cast<float>(10.0 * std::log10(static_cast<double>(power) / windowPower + 1e-20));
    }
    return energy;
}

Spectrogram computeSpectrogram(const Audio& audio, const FrameGrid& grid, std::size_t firstFrame, std::size_t count) {
    Spectrogram s;
    s.grid = grid;
    s.firstFrame = std::min(firstFrame, grid.frames);
    s.frames = computeSpectrogramInto(audio, grid, s.firstFrame, count, s.magnitude);
    return s;
}

std::size_t computeSpectrogramInto(const Audio& audio, const FrameGrid& grid, std::size_t firstFrame, std::size_t count,
                                   std::vector<float>& magnitude) {
    firstFrame = std::min(firstFrame, grid.frames);
    const std::size_t frames = std::min(count, grid.frames - firstFrame);
    const std::size_t bins = grid.bins;
    magnitude.resize(frames * bins);
    if (frames == 0) {
        return 0;
    }
    const std::vector<float> w = hann(grid.window);

    std::unique_ptr<float, FftwFree> in(static_cast<float*>(fftwf_malloc(sizeof(float) * grid.fftSize)));
    std::unique_ptr<fftwf_complex, FftwFree> out(
        static_cast<fftwf_complex*>(fftwf_malloc(sizeof(fftwf_complex) * (grid.fftSize / 2 + 1))));
    VKFACE_CHECK(in && out);
    std::unique_ptr<fftwf_plan_s, PlanDestroy> plan;
    {
        std::lock_guard lock(plannerMutex());
        plan.reset(fftwf_plan_dft_r2c_1d(static_cast<int>(grid.fftSize), in.get(), out.get(), FFTW_ESTIMATE));
    }
    VKFACE_CHECK(plan != nullptr);
    std::fill(in.get() + grid.window, in.get() + grid.fftSize, 0.0f);

    for (std::size_t f = 0; f < frames; ++f) {
        const float* x = audio.samples.data() + (firstFrame + f) * grid.hop;
        for (std::size_t i = 0; i < grid.window; ++i) {
            in.get()[i] = x[i] * w[i];
        }
        fftwf_execute(plan.get());
        float* row = magnitude.data() + f * bins;
        for (std::size_t k = 0; k < bins; ++k) {
            const float re = out.get()[k][0];
            const float im = out.get()[k][1];
            row[k] = std::sqrt(re * re + im * im);
        }
    }
    return frames;
}

} // namespace vkface::align
