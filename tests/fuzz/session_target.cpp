#include "capture/replay.hpp"
#include "tests/fuzz/split.hpp"

namespace vkface::fuzz {

namespace {

// Reads a source to its end, at most `limit` events (a fuzz input is small; this bounds a stream of
// empty records).
template <class Source, class Item>
Result<void> drain(Source* source, Item& item, int limit = 4096) {
    if (source == nullptr) {
        return {};
    }
    for (int i = 0; i < limit; ++i) {
        VKFACE_ASSIGN(capture::SourceEvent event, source->next(item));
        if (event == capture::SourceEvent::End) {
            return {};
        }
    }
    return {};
}

Result<void> replay(const std::filesystem::path& folder) {
    VKFACE_ASSIGN(std::unique_ptr<capture::Replay> r, capture::openReplay(folder, {.speed = 0}));
    capture::Frame frame;
    VKFACE_TRY(drain(r->mouth.get(), frame));
    VKFACE_TRY(drain(r->eye.get(), frame));
    capture::ImuSample sample;
    VKFACE_TRY(drain(r->imu.get(), sample));
    capture::AudioChunk chunk;
    VKFACE_TRY(drain(r->audio.get(), chunk));
    VKFACE_TRY(capture::readPrompts(r->session));
    return {};
}

} // namespace

bool loadSession(Bytes data) {
    const std::vector<Bytes> parts = splitParts(data, 1 + capture::kAllStreams.size());
    const std::filesystem::path folder = scratchFolder() / "session";
    std::filesystem::create_directories(folder);
    writeFile(folder / "manifest.json", parts[0]);
    for (std::size_t i = 0; i < capture::kAllStreams.size(); ++i) {
        const std::filesystem::path file =
            folder / (std::string(capture::streamName(capture::kAllStreams[i])) + ".vkrec");
        if (i + 1 < parts.size()) {
            writeFile(file, parts[i + 1]);
        } else {
            std::filesystem::remove(file);
        }
    }
    Result<void> replayed = replay(folder);
    if (!replayed) {
        VKFACE_CHECK(!replayed.error().message.empty());
        return false;
    }
    return true;
}

} // namespace vkface::fuzz
