#include "tools/lib/progress.hpp"

#include <fmt/format.h>

#include <cmath>
#include <unistd.h>

namespace vkface::tools {

namespace {

std::string duration(double seconds) {
    const auto s = static_cast<long long>(std::llround(seconds));
    if (s < 60) {
        return fmt::format("{} s", s);
    }
    if (s < 3600) {
        return fmt::format("{} min {:02} s", s / 60, s % 60);
    }
    return fmt::format("{} h {:02} min", s / 3600, (s % 3600) / 60);
}

} // namespace

std::string progressLine(const std::string& what, const std::string& unit, std::uint64_t done, std::uint64_t total,
                         double seconds) {
    std::string line =
        total > 0 ? fmt::format("{}: {}/{} {}", what, done, total, unit) : fmt::format("{}: {} {}", what, done, unit);
    if (seconds > 0 && done > 0) {
        const double rate = static_cast<double>(done) / seconds;
        line += fmt::format(", {:.3g} {}/s", rate, unit);
        if (total > done) {
            line += ", " + duration(static_cast<double>(total - done) / rate) + " left";
        }
    }
    return line;
}

Progress::Progress(std::string what, std::uint64_t total, std::string unit)
    : Progress(std::move(what), total, std::move(unit), stderr, ::isatty(STDERR_FILENO) == 1) {}

Progress::Progress(std::string what, std::uint64_t total, std::string unit, std::FILE* out, bool enabled)
    : what_(std::move(what))
    , unit_(std::move(unit))
    , total_(total)
    , out_(out)
    , enabled_(enabled) {}

Progress::~Progress() {
    finish();
}

void Progress::update(std::uint64_t done, std::string_view detail) {
    if (!enabled_) {
        return;
    }
    const Clock::time_point now = Clock::now();
    if (drawn_ && now - lastDraw_ < std::chrono::milliseconds(100) && done != total_) {
        return;
    }
    lastDraw_ = now;
    drawn_ = true;
    const double seconds = std::chrono::duration<double>(now - start_).count();
    // \r and "erase to the end of the line": the new line overwrites the old in place.
    fmt::print(out_, "\r{}{}{}\x1b[K", progressLine(what_, unit_, done, total_, seconds), detail.empty() ? "" : "  ",
               detail);
    std::fflush(out_);
}

void Progress::stage(std::string_view stage) {
    if (!enabled_) {
        return;
    }
    lastDraw_ = Clock::now();
    drawn_ = true;
    const double seconds = std::chrono::duration<double>(lastDraw_ - start_).count();
    fmt::print(out_, "\r{}: {}, {} so far\x1b[K", what_, stage, duration(seconds));
    std::fflush(out_);
}

void Progress::finish() {
    if (enabled_ && drawn_) {
        fmt::print(out_, "\r\x1b[K");
        std::fflush(out_);
    }
    drawn_ = false;
}

} // namespace vkface::tools
