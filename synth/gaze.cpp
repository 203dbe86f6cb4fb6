#include "synth/gaze.hpp"

#include "synth/random.hpp"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace vkface::synth {

namespace {

struct Fixation {
    double start = 0;                          // when the saccade to it starts
    double arrive = 0;                         // when the saccade ends and the gaze rests
    glm::dvec2 from{0.0}, at{0.0}, drift{0.0}; // degrees (yaw, pitch); drift in degrees per second
};

glm::dvec2 drawTarget(Random& rng) {
    if (rng.chance(1.0 / 3.0)) {
        return {rng.uniform(-5.0, 5.0), rng.uniform(-4.0, 4.0)};
    }
    // People look down more readily than up.
    return {rng.uniform(-kMaxGazeYawDegrees, kMaxGazeYawDegrees),
            rng.uniform(-kMaxGazePitchDegrees, 0.7 * kMaxGazePitchDegrees)};
}

// Minimum jerk: 0 at u = 0, 1 at u = 1, with zero velocity and acceleration at both ends.
double minimumJerk(double u) {
    u = std::clamp(u, 0.0, 1.0);
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

} // namespace

std::vector<renderer::Gaze> gazeCurve(std::uint64_t seed, double duration, double tempo, double rate) {
    Random rng(seed);
    std::vector<Fixation> fixations;
    Fixation first;
    first.at = drawTarget(rng);
    first.from = first.at;
    fixations.push_back(first);
    // Each fixation lasts 0.15 s plus an exponential wait (mean 0.45 s at tempo 1), at most kMaxFixationSeconds.
    double t = 0;
    while (t <= duration) {
        Fixation& last = fixations.back();
        const double rest =
            std::min(kMinFixationSeconds + rng.exponential(0.45 / std::max(tempo, 0.25)), kMaxFixationSeconds);
        last.drift = {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
        Fixation next;
        next.start = last.arrive + rest;
        next.from = last.at + last.drift * rest;
        next.at = drawTarget(rng);
        const double amplitude = glm::length(next.at - next.from);
        next.arrive = next.start + kSaccadeBaseSeconds + kSaccadeSecondsPerDegree * amplitude;
        t = next.arrive;
        fixations.push_back(next);
    }

    const auto samples = static_cast<std::size_t>(std::floor(duration * rate)) + 1;
    std::vector<renderer::Gaze> out(samples);
    std::size_t f = 0;
    for (std::size_t i = 0; i < samples; ++i) {
        const double time = static_cast<double>(i) / rate;
        while (f + 1 < fixations.size() && fixations[f + 1].start <= time) {
            ++f;
        }
        const Fixation& x = fixations[f];
        glm::dvec2 degrees;
        if (time < x.arrive) { // in the saccade to it
            degrees = x.from + (x.at - x.from) * minimumJerk((time - x.start) / (x.arrive - x.start));
        } else {
            degrees = x.at + x.drift * (time - x.arrive);
        }
        out[i] = {glm::radians(static_cast<float>(degrees.x)), glm::radians(static_cast<float>(degrees.y))};
    }
    return out;
}

} // namespace vkface::synth
