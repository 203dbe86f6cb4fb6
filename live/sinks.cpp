#include "live/sinks.hpp"

namespace vkface::live {

namespace {

class CsvSink final : public WeightSink {
public:
    CsvSink(std::filesystem::path path, std::unique_ptr<WeightCsvWriter> writer)
        : path_(std::move(path))
        , writer_(std::move(writer)) {}
    std::string name() const override { return "weights CSV " + path_.string(); }
    Result<void> write(const WeightRecord& record) override { return writer_->write(record); }
    Result<void> finish() override { return writer_->close(); }

private:
    std::filesystem::path path_;
    std::unique_ptr<WeightCsvWriter> writer_;
};

} // namespace

Result<std::unique_ptr<WeightSink>> csvSink(const std::filesystem::path& path) {
    VKFACE_ASSIGN(std::unique_ptr<WeightCsvWriter> writer, WeightCsvWriter::create(path));
    return std::unique_ptr<WeightSink>(std::make_unique<CsvSink>(path, std::move(writer)));
}

} // namespace vkface::live
