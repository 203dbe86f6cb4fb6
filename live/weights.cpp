#include "live/weights.hpp"

#include "rig/labels.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <system_error>

namespace vkface::live {

struct WeightCsvWriter::State {
    std::filesystem::path path;
    std::filesystem::path partial;
    std::FILE* file = nullptr;
};

// The format's one writer (rig/labels.hpp); its strings end in a newline, which these leave off.
std::string weightCsvHeader() {
    std::vector<std::size_t> all(rig::kShapeCount);
    for (std::size_t i = 0; i < all.size(); ++i) {
        all[i] = i;
    }
    std::string line = rig::formatLabelHeader(all);
    line.pop_back();
    return line;
}

std::string weightCsvRow(const WeightRecord& r) {
    std::string line = rig::formatLabelRow(long(r.frame), r.time, r.weights, r.neutral ? 1.0f : 0.0f);
    line.pop_back();
    return line;
}

Result<std::unique_ptr<WeightCsvWriter>> WeightCsvWriter::create(const std::filesystem::path& path) {
    std::unique_ptr<WeightCsvWriter> w(new WeightCsvWriter);
    w->state_ = std::make_unique<State>();
    w->state_->path = path;
    w->state_->partial = path;
    w->state_->partial += ".partial";
    w->state_->file = std::fopen(w->state_->partial.c_str(), "wb");
    if (!w->state_->file) {
        return makeError(fmt::format("cannot write the weights CSV {}: {} (does its folder exist?)",
                                     w->state_->partial.string(), std::generic_category().message(errno)));
    }
    const std::string header = weightCsvHeader() + "\n";
    if (std::fputs(header.c_str(), w->state_->file) < 0) {
        return makeError(fmt::format("cannot write {}", w->state_->partial.string()));
    }
    return w;
}

WeightCsvWriter::~WeightCsvWriter() {
    if (state_ && state_->file) {
        std::fclose(state_->file);
        std::error_code ec;
        std::filesystem::remove(state_->partial, ec); // never closed: no file under the name
    }
}

Result<void> WeightCsvWriter::write(const WeightRecord& record) {
    VKFACE_CHECK(state_ && state_->file);
    const std::string line = weightCsvRow(record) + "\n";
    if (std::fputs(line.c_str(), state_->file) < 0) {
        return makeError(fmt::format("cannot write {} (disk full?)", state_->partial.string()));
    }
    ++rows_;
    return {};
}

Result<void> WeightCsvWriter::close() {
    if (!state_ || !state_->file) {
        return {};
    }
    const bool flushed = std::fflush(state_->file) == 0;
    const bool closed = std::fclose(state_->file) == 0;
    state_->file = nullptr;
    std::error_code ec;
    if (!flushed || !closed) {
        std::filesystem::remove(state_->partial, ec);
        return makeError(fmt::format("cannot finish {} (disk full?)", state_->path.string()));
    }
    std::filesystem::rename(state_->partial, state_->path, ec);
    if (ec) {
        std::filesystem::remove(state_->partial, ec);
        return makeError(fmt::format("cannot rename the weights CSV into {}: {}", state_->path.string(), ec.message()));
    }
    return {};
}

} // namespace vkface::live
