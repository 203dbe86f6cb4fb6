#include "live/sinks.hpp"

#include <cmath>
#include <optional>

namespace vkface::live {

namespace {

// A row per instant: the labels format wants times that increase, and a record that shares its time with
// the one before (weight_output.hpp) is the fuller state of that instant, so it takes that row's place. The
// row is written when a later instant comes, or at the end.
class CsvSink final : public WeightSink {
public:
    CsvSink(std::filesystem::path path, std::unique_ptr<WeightCsvWriter> writer)
        : path_(std::move(path))
        , writer_(std::move(writer)) {}
    std::string name() const override { return "weights CSV " + path_.string(); }
    Result<void> write(const WeightRecord& record) override {
        // Compared as the file writes them (microseconds), so that two rows never read as one time.
        if (pending_ && std::llround(record.time * 1e6) > std::llround(pending_->time * 1e6)) {
            VKFACE_TRY(writer_->write(*pending_));
        }
        pending_ = record;
        return {};
    }
    Result<void> finish() override {
        if (pending_) {
            VKFACE_TRY(writer_->write(*pending_));
            pending_.reset();
        }
        return writer_->close();
    }

private:
    std::filesystem::path path_;
    std::unique_ptr<WeightCsvWriter> writer_;
    std::optional<WeightRecord> pending_;
};

} // namespace

Result<std::unique_ptr<WeightSink>> csvSink(const std::filesystem::path& path) {
    VKFACE_ASSIGN(std::unique_ptr<WeightCsvWriter> writer, WeightCsvWriter::create(path));
    return std::unique_ptr<WeightSink>(std::make_unique<CsvSink>(path, std::move(writer)));
}

} // namespace vkface::live
