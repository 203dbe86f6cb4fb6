#include "capture/session.hpp"

#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <zstd.h>

namespace vkface::capture {

namespace {

constexpr std::uint32_t kMaxDimension = 16384;

// nlohmann's value() throws when a field is there with another type; a manifest or stream header is input,
// so every field read with value() is checked here first.
bool fieldIs(const nlohmann::json& object, const char* key, bool (nlohmann::json::*is)() const noexcept) {
    return !object.contains(key) || (object[key].*is)();
}

Result<void> checkManifest(const nlohmann::json& m, const std::string& path) {
    if (!fieldIs(m, "format", &nlohmann::json::is_string) ||
        !fieldIs(m, "version", &nlohmann::json::is_number_integer) ||
        !fieldIs(m, "complete", &nlohmann::json::is_boolean) ||
        !fieldIs(m, "startNs", &nlohmann::json::is_number_integer) ||
        !fieldIs(m, "created", &nlohmann::json::is_string) || !fieldIs(m, "stopReason", &nlohmann::json::is_string)) {
        return makeError(fmt::format(
            "{} is damaged: its format, version, complete, startNs, created or stopReason field has the wrong type",
            path));
    }
    if (m.contains("streams") && m["streams"].is_object()) {
        for (const auto& [name, entry] : m["streams"].items()) {
            if (!entry.is_object() || !fieldIs(entry, "file", &nlohmann::json::is_string) ||
                !fieldIs(entry, "source", &nlohmann::json::is_string)) {
                return makeError(fmt::format("{} is damaged: its entry for stream '{}' is not an object with a file "
                                             "and a source named by strings",
                                             path, name));
            }
        }
    }
    return {};
}

} // namespace

Result<SessionReader> SessionReader::open(const std::filesystem::path& folder) {
    const std::filesystem::path path = folder / "manifest.json";
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("{} is not a vkface session: it has no manifest.json", folder.string()));
    }
    SessionReader reader;
    reader.folder_ = folder;
    reader.manifest_ = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    const nlohmann::json& m = reader.manifest_;
    if (m.is_discarded() || !m.is_object()) {
        return makeError(fmt::format("{} is damaged: it is not valid JSON", path.string()));
    }
    VKFACE_TRY(checkManifest(m, path.string()));
    if (m.value("format", "") != "vkface-session" || !m.contains("streams") || !m["streams"].is_object()) {
        return makeError(fmt::format("{} is not a vkface session manifest", path.string()));
    }
    if (m.value("version", 0) != 1) {
        return makeError(fmt::format("{} has session format version {}; this vkface reads version 1", path.string(),
                                     m.value("version", 0)));
    }
    return reader;
}

bool SessionReader::complete() const {
    return manifest_.value("complete", false);
}

bool SessionReader::has(StreamId stream) const {
    return manifest_["streams"].contains(streamName(stream));
}

std::optional<std::string> SessionReader::source(StreamId stream) const {
    if (!has(stream)) {
        return std::nullopt;
    }
    return manifest_["streams"][streamName(stream)].value("source", "");
}

std::optional<std::uint64_t> SessionReader::expectedRecords(StreamId stream) const {
    if (!complete() || !has(stream)) {
        return std::nullopt;
    }
    const nlohmann::json& s = manifest_["streams"][streamName(stream)];
    if (!s.contains("records") || !s["records"].is_number_unsigned()) {
        return std::nullopt;
    }
    return s["records"].get<std::uint64_t>();
}

std::filesystem::path SessionReader::file(StreamId stream) const {
    std::string name = std::string(streamName(stream)) + ".vkrec";
    if (has(stream)) {
        name = manifest_["streams"][streamName(stream)].value("file", name);
    }
    return folder_ / std::filesystem::path(name).filename();
}

Result<StreamReader> StreamReader::open(const SessionReader& session, StreamId stream) {
    if (!session.has(stream)) {
        return makeError(fmt::format("session {} has no {} stream", session.folder().string(), streamName(stream)));
    }
    VKFACE_ASSIGN(RecordReader reader, RecordReader::open(session.file(stream)));
    if (!reader.header().is_object() || !fieldIs(reader.header(), "stream", &nlohmann::json::is_string) ||
        !fieldIs(reader.header(), "codec", &nlohmann::json::is_string)) {
        return makeError(fmt::format("{} is damaged: its header is not an object with the stream and codec named by "
                                     "strings",
                                     reader.path().string()));
    }
    if (reader.header().value("stream", "") != streamName(stream)) {
        return makeError(fmt::format("{} holds stream '{}', not '{}'", reader.path().string(),
                                     reader.header().value("stream", "?"), streamName(stream)));
    }
    return StreamReader(stream, std::move(reader), session.expectedRecords(stream));
}

Result<bool> StreamReader::next(Record& record) {
    VKFACE_ASSIGN(bool more, reader_.next(record));
    if (more || !expected_) {
        return more;
    }
    if (reader_.records() < *expected_ || reader_.tornTail()) {
        return makeError(fmt::format("{} is truncated: it holds {} whole records, but the session finished with {}; "
                                     "the file was cut short after the recording",
                                     reader_.path().string(), reader_.records(), *expected_));
    }
    return false;
}

Result<void> decodeFrame(const Record& record, VideoCodec codec, Frame& frame) {
    FrameRecordPrefix p{};
    if (record.payload.size() < sizeof(p)) {
        return makeError(fmt::format("a frame record of {} bytes is too short", record.payload.size()));
    }
    std::memcpy(&p, record.payload.data(), sizeof(p));
    if (p.format > static_cast<std::uint32_t>(PixelFormat::Bgra8) || p.width == 0 || p.height == 0 ||
        p.width > kMaxDimension || p.height > kMaxDimension) {
        return makeError(
            fmt::format("a frame record has an impossible shape ({}x{}, format {})", p.width, p.height, p.format));
    }
    const std::span<const std::uint8_t> data(record.payload.data() + sizeof(p), record.payload.size() - sizeof(p));
    const auto format = static_cast<PixelFormat>(p.format);
    const std::uint64_t bytes = std::uint64_t{p.width} * p.height * bytesPerPixel(format);
    // The pixels the record stands for are checked against what it holds before the frame is allocated: a
    // damaged 24-byte prefix must not cost a gigabyte.
    const unsigned long long content =
        codec == VideoCodec::Raw ? data.size() : ZSTD_getFrameContentSize(data.data(), data.size());
    if (content != bytes) {
        return makeError(fmt::format("a {}x{} {} frame record holds {} of pixels instead of {} bytes", p.width,
                                     p.height, pixelFormatName(format),
                                     codec == VideoCodec::Raw || content < ZSTD_CONTENTSIZE_ERROR
                                         ? fmt::format("{} bytes", content)
                                         : std::string("a compressed block of no known size"),
                                     bytes));
    }
    frame.reshape(p.width, p.height, format);
    if (codec == VideoCodec::Raw) {
        std::copy(data.begin(), data.end(), frame.pixels.begin());
    } else {
        const std::size_t n = ZSTD_decompress(frame.pixels.data(), frame.pixels.size(), data.data(), data.size());
        if (ZSTD_isError(n) || n != frame.pixels.size()) {
            return makeError(fmt::format("a {}x{} frame record does not decompress ({})", p.width, p.height,
                                         ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size"));
        }
    }
    frame.timeNs = record.timeNs;
    frame.sequence = p.sequence;
    frame.droppedBefore = p.droppedBefore;
    return {};
}

Result<ImuSample> decodeImu(const Record& record) {
    std::array<float, 6> values{};
    if (record.payload.size() != sizeof(values)) {
        return makeError(fmt::format("an IMU record of {} bytes, not {}", record.payload.size(), sizeof(values)));
    }
    std::memcpy(values.data(), record.payload.data(), sizeof(values));
    return ImuSample{record.timeNs, {values[0], values[1], values[2]}, {values[3], values[4], values[5]}};
}

Result<void> decodeAudio(const Record& record, AudioChunk& chunk) {
    std::array<std::uint32_t, 2> format{};
    if (record.payload.size() < sizeof(format)) {
        return makeError("an audio record too short for its format");
    }
    std::memcpy(format.data(), record.payload.data(), sizeof(format));
    const std::size_t bytes = record.payload.size() - sizeof(format);
    if (format[0] == 0 || format[1] == 0 || format[1] > 64 || bytes % (2 * format[1]) != 0) {
        return makeError(fmt::format("an audio record with an impossible format ({} Hz, {} channels, {} bytes)",
                                     format[0], format[1], bytes));
    }
    chunk.timeNs = record.timeNs;
    chunk.sampleRate = format[0];
    chunk.channels = format[1];
    chunk.samples.resize(bytes / 2);
    std::memcpy(chunk.samples.data(), record.payload.data() + sizeof(format), bytes);
    return {};
}

Result<nlohmann::json> decodePrompt(const Record& record) {
    nlohmann::json cue = nlohmann::json::parse(record.payload.begin(), record.payload.end(), nullptr, false);
    if (cue.is_discarded()) {
        return makeError("a prompt record is not valid JSON");
    }
    return cue;
}

} // namespace vkface::capture
