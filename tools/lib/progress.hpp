// One progress line for long work (rendering a video, replaying in real time, benchmark runs, a batch of
// alignments): "rendering: 120/300 frames, 29.8 frames/s, 6 s left", redrawn in place on stderr at most ten
// times a second. Only when stderr is a terminal: redirected to a file or a pipe, it writes nothing, so logs
// and tests see only the commands' own output. Not thread-safe (one thread reports).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace vkface::tools {

// The line for `done` of `total` items (total 0: unknown) after `seconds`; what Progress draws.
std::string progressLine(const std::string& what, const std::string& unit, std::uint64_t done, std::uint64_t total,
                         double seconds);

class Progress {
public:
    // Draws on stderr if it is a terminal.
    Progress(std::string what, std::uint64_t total, std::string unit);
    // Draws on `out` when `enabled` (for tests).
    Progress(std::string what, std::uint64_t total, std::string unit, std::FILE* out, bool enabled);
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;
    ~Progress(); // clears the line

    // `done` items so far, and what is being worked on (a file name; may be empty); redraws if the last
    // line is 100 ms old (or this is the last item).
    void update(std::uint64_t done, std::string_view detail = {});
    // For work in stages of unequal length (one long alignment): "aligning: <stage>, 12 s" instead of a count
    // and a rate that would mean nothing. Always redraws (stages change seldom).
    void stage(std::string_view stage);
    // Clears the line, so that the command's next output starts at the left.
    void finish();

private:
    using Clock = std::chrono::steady_clock;
    std::string what_, unit_;
    std::uint64_t total_;
    std::FILE* out_;
    bool enabled_;
    bool drawn_ = false;
    Clock::time_point start_ = Clock::now();
    Clock::time_point lastDraw_{};
};

} // namespace vkface::tools
