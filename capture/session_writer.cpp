#include "capture/session.hpp"

#include "capture/clock.hpp"
#include "core/files.hpp"

#include <chrono>
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <iterator>
#include <zstd.h>

namespace vkface::capture {

namespace {

constexpr int kManifestVersion = 1;

struct FreeZstd {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};

struct StreamEntry {
    StreamId id;
    const char* name;
    const char* kind;
};

// In StreamId order.
constexpr StreamEntry kStreams[] = {{StreamId::Mouth, "mouth", "video"},
                                    {StreamId::Eye, "eye", "video"},
                                    {StreamId::Imu, "imu", "imu"},
                                    {StreamId::Audio, "audio", "audio"},
                                    {StreamId::Prompts, "prompts", "prompts"}};
static_assert(std::size(kStreams) == kAllStreams.size());

const StreamEntry& entryOf(StreamId id) {
    const StreamEntry& e = kStreams[static_cast<std::size_t>(id)];
    VKFACE_CHECK(e.id == id);
    return e;
}

} // namespace

const char* streamName(StreamId stream) {
    return entryOf(stream).name;
}

bool isVideo(StreamId stream) {
    return stream == StreamId::Mouth || stream == StreamId::Eye;
}

const char* videoCodecName(VideoCodec codec) {
    return codec == VideoCodec::Raw ? "raw" : "zstd";
}

std::optional<VideoCodec> parseVideoCodec(std::string_view name) {
    if (name == "raw") {
        return VideoCodec::Raw;
    }
    if (name == "zstd") {
        return VideoCodec::Zstd;
    }
    return std::nullopt;
}

struct SessionWriter::Stream {
    RecordWriter writer;
    std::vector<std::uint8_t> packed;     // rows of a strided frame, packed
    std::vector<std::uint8_t> compressed; // zstd output
    std::unique_ptr<ZSTD_CCtx, FreeZstd> zstd;
};

Result<std::unique_ptr<SessionWriter>> SessionWriter::create(const std::filesystem::path& folder, SessionLayout layout,
                                                             SessionOptions options) {
    std::error_code ec;
    if (std::filesystem::exists(folder, ec)) {
        if (!std::filesystem::is_directory(folder, ec) || !std::filesystem::is_empty(folder, ec)) {
            return makeError(fmt::format("{} already exists and is not an empty folder: choose a new folder for "
                                         "the session",
                                         folder.string()));
        }
    } else if (!std::filesystem::create_directories(folder, ec)) {
        return makeError(fmt::format("cannot create the session folder {}: {}", folder.string(), ec.message()));
    }
    std::unique_ptr<SessionWriter> session(new SessionWriter());
    session->folder_ = folder;
    session->layout_ = std::move(layout);
    session->options_ = options;
    FileIo& io = options.io != nullptr ? *options.io : systemFileIo();

    nlohmann::json& m = session->manifest_;
    m["format"] = "vkface-session";
    m["version"] = kManifestVersion;
    m["created"] = fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", fmt::gmtime(std::time(nullptr)));
    m["clock"] = "CLOCK_MONOTONIC, nanoseconds";
    m["startNs"] = monotonicNs();
    m["complete"] = false;
    m["streams"] = nlohmann::json::object();
    for (StreamId id : kAllStreams) {
        const auto& source = session->layout_.sources[static_cast<std::size_t>(id)];
        if (!source) {
            continue;
        }
        nlohmann::json header{{"stream", streamName(id)}, {"kind", entryOf(id).kind}};
        if (isVideo(id)) {
            header["codec"] = videoCodecName(options.codec);
        }
        nlohmann::json entry = header;
        entry["file"] = std::string(streamName(id)) + ".vkrec";
        entry["source"] = *source;
        m["streams"][streamName(id)] = entry;

        VKFACE_ASSIGN(RecordWriter writer,
                      RecordWriter::create(folder / entry["file"].get<std::string>(), header, io, options.writer));
        auto stream = std::make_unique<Stream>(Stream{std::move(writer), {}, {}, nullptr});
        if (isVideo(id) && options.codec == VideoCodec::Zstd) {
            stream->zstd.reset(ZSTD_createCCtx());
            VKFACE_CHECK(stream->zstd != nullptr);
            ZSTD_CCtx_setParameter(stream->zstd.get(), ZSTD_c_compressionLevel, options.zstdLevel);
        }
        session->streams_[static_cast<std::size_t>(id)] = std::move(stream);
    }
    VKFACE_TRY(session->writeManifest(false, ""));
    return session;
}

SessionWriter::~SessionWriter() = default;

SessionWriter::Stream& SessionWriter::stream(StreamId id) {
    Stream* s = streams_[static_cast<std::size_t>(id)].get();
    VKFACE_CHECK_MSG(s != nullptr, "writing a stream the session layout does not have");
    return *s;
}

Result<void> SessionWriter::writeManifest(bool complete, const std::string& stopReason) {
    manifest_["complete"] = complete;
    if (complete) {
        manifest_["stopReason"] = stopReason;
        for (StreamId id : kAllStreams) {
            if (has(id)) {
                const StreamSummary s = summary(id);
                manifest_["streams"][streamName(id)]["records"] = s.records;
                manifest_["streams"][streamName(id)]["bytes"] = s.bytes;
            }
        }
    }
    // Written to a temporary file and renamed over the old one, so a reader never sees half a manifest.
    const std::filesystem::path target = folder_ / "manifest.json";
    if (Result<void> written = replaceFile(target, manifest_.dump(2) + "\n"); !written) {
        return std::move(written).error().context(fmt::format("writing the session manifest {}", target.string()));
    }
    return {};
}

Result<void> SessionWriter::writeFrame(StreamId id, const Frame& frame) {
    VKFACE_CHECK(isVideo(id));
    Stream& s = stream(id);
    const std::size_t rowBytes = static_cast<std::size_t>(frame.width) * bytesPerPixel(frame.format);
    const std::size_t bytes = rowBytes * frame.height;
    VKFACE_CHECK(frame.height > 0 && frame.rowBytes >= rowBytes &&
                 frame.pixels.size() >= static_cast<std::size_t>(frame.rowBytes) * (frame.height - 1) + rowBytes);
    std::span<const std::uint8_t> pixels(frame.pixels.data(), bytes);
    if (frame.rowBytes != rowBytes) {
        s.packed.resize(bytes);
        for (std::uint32_t y = 0; y < frame.height; ++y) {
            std::span<const std::uint8_t> row = frame.row(y);
            std::copy(row.begin(), row.end(), s.packed.begin() + static_cast<std::ptrdiff_t>(y * rowBytes));
        }
        pixels = s.packed;
    }
    const FrameRecordPrefix prefix{frame.sequence, frame.droppedBefore, frame.width, frame.height,
                                   static_cast<std::uint32_t>(frame.format)};
    std::span<const std::uint8_t> data = pixels;
    if (s.zstd) {
        s.compressed.resize(ZSTD_compressBound(pixels.size()));
        const std::size_t n =
            ZSTD_compress2(s.zstd.get(), s.compressed.data(), s.compressed.size(), pixels.data(), pixels.size());
        VKFACE_CHECK_MSG(!ZSTD_isError(n), "zstd compression into a buffer of ZSTD_compressBound bytes failed");
        data = std::span<const std::uint8_t>(s.compressed.data(), n);
    }
    const std::span<const std::uint8_t> parts[] = {{reinterpret_cast<const std::uint8_t*>(&prefix), sizeof(prefix)},
                                                   data};
    return s.writer.append(RecordType::Data, frame.timeNs, parts);
}

Result<void> SessionWriter::writeImu(const ImuSample& sample) {
    std::array<float, 6> values{sample.gyro[0],  sample.gyro[1],  sample.gyro[2],
                                sample.accel[0], sample.accel[1], sample.accel[2]};
    return stream(StreamId::Imu)
        .writer.append(RecordType::Data, sample.timeNs,
                       {reinterpret_cast<const std::uint8_t*>(values.data()), sizeof(values)});
}

Result<void> SessionWriter::writeAudio(const AudioChunk& chunk) {
    VKFACE_CHECK(chunk.channels > 0 && chunk.samples.size() % chunk.channels == 0);
    const std::array<std::uint32_t, 2> format{chunk.sampleRate, chunk.channels};
    const std::span<const std::uint8_t> parts[] = {
        {reinterpret_cast<const std::uint8_t*>(format.data()), sizeof(format)},
        {reinterpret_cast<const std::uint8_t*>(chunk.samples.data()), chunk.samples.size() * sizeof(std::int16_t)}};
    return stream(StreamId::Audio).writer.append(RecordType::Data, chunk.timeNs, parts);
}

Result<void> SessionWriter::writePrompt(std::int64_t timeNs, const nlohmann::json& cue) {
    const std::string text = cue.dump();
    return stream(StreamId::Prompts)
        .writer.append(RecordType::Data, timeNs, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

Result<void> SessionWriter::writeGap(StreamId id, std::int64_t timeNs) {
    return stream(id).writer.append(RecordType::Gap, timeNs, std::span<const std::uint8_t>());
}

StreamSummary SessionWriter::summary(StreamId id) const {
    const Stream* s = streams_[static_cast<std::size_t>(id)].get();
    return s ? StreamSummary{s->writer.records(), s->writer.bytes()} : StreamSummary{};
}

Result<void> SessionWriter::finish(const std::string& stopReason) {
    VKFACE_CHECK_MSG(!finished_, "SessionWriter::finish called twice");
    finished_ = true;
    std::optional<Error> first;
    for (auto& s : streams_) {
        if (s) {
            Result<void> closed = s->writer.close();
            if (!closed && !first) {
                first = closed.error();
            }
        }
    }
    Result<void> manifest = writeManifest(true, stopReason);
    if (first) {
        return *first;
    }
    return manifest;
}

} // namespace vkface::capture
