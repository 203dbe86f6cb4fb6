#include "live/stats.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sys/resource.h>

namespace vkface::live {

void LatencySamples::add(std::int64_t ns) {
    std::lock_guard lock(mutex_);
    all_.push_back(ns);
}

LatencySummary LatencySamples::summarize(std::vector<std::int64_t> s) {
    LatencySummary out;
    out.count = s.size();
    if (s.empty()) {
        return out;
    }
    std::sort(s.begin(), s.end());
    // Nearest rank: the smallest sample with at least p of them at or below it.
    auto rank = [&s](double p) {
        const std::size_t k = static_cast<std::size_t>(std::ceil(p * double(s.size())));
        return double(s[std::clamp<std::size_t>(k, 1, s.size()) - 1]) * 1e-6;
    };
    out.medianMs = rank(0.5);
    out.p95Ms = rank(0.95);
    out.maxMs = double(s.back()) * 1e-6;
    return out;
}

LatencySummary LatencySamples::summary() const {
    std::lock_guard lock(mutex_);
    return summarize(all_);
}

LatencySummary LatencySamples::recent() {
    std::lock_guard lock(mutex_);
    std::vector<std::int64_t> part(all_.begin() + std::ptrdiff_t(recentStart_), all_.end());
    recentStart_ = all_.size();
    return summarize(std::move(part));
}

void ErrorAccumulator::add(const RigWeights& predicted, const RigWeights& truth) {
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        sum_[i] += std::abs(double(predicted[i]) - double(truth[i]));
    }
    ++frames_;
}

ErrorSummary ErrorAccumulator::summary() const {
    ErrorSummary e;
    e.frames = frames_;
    if (frames_ == 0) {
        return e;
    }
    std::array<std::size_t, kGroupCount> count{};
    double total = 0;
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        e.shape[i] = sum_[i] / double(frames_);
        total += e.shape[i];
        const auto g = static_cast<std::size_t>(rig::shapes()[i].group);
        e.group[g] += e.shape[i];
        ++count[g];
    }
    e.overall = total / double(rig::kShapeCount);
    for (std::size_t g = 0; g < kGroupCount; ++g) {
        e.group[g] = count[g] ? e.group[g] / double(count[g]) : 0.0;
    }
    return e;
}

std::string describeError(const ErrorSummary& e) {
    std::string text = fmt::format("{:.4f} overall", e.overall);
    const char* sep = "; ";
    for (rig::Group g : {rig::Group::Speech, rig::Group::Tongue, rig::Group::FacsMouth, rig::Group::Eye}) {
        text += fmt::format("{}{} {:.4f}", sep, rig::groupName(g), e.group[static_cast<std::size_t>(g)]);
        sep = ", ";
    }
    return text;
}

double processCpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    auto seconds = [](const timeval& tv) { return double(tv.tv_sec) + double(tv.tv_usec) * 1e-6; };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

} // namespace vkface::live
