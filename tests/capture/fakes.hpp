// Synthetic sources and a scratch folder for the capture tests.
#pragma once

#include "tests/support/temp_dir.hpp"

#include "capture/record_file.hpp"
#include "capture/source.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>

namespace vkface::capture::testing {

// A fresh folder under the system's temporary directory, removed with everything in it on destruction.
using ::vkface::testing::TempDir;

// Accepts writes up to a byte budget, then behaves as a full disk: a short write, then ENOSPC. Counts
// fdatasync calls.
class FullDisk final : public FileIo {
public:
    explicit FullDisk(std::size_t budget)
        : budget_(budget) {}
    ssize_t writev(int fd, const iovec* parts, int count) override;
    int fdatasync(int fd) override;
    int ftruncate(int fd, off_t length) override;
    int syncs() const { return syncs_; }

private:
    std::size_t budget_;
    std::size_t written_ = 0;
    int syncs_ = 0;
};

// Frames whose pixels are a function of their sequence number, so any frame read back can be checked alone.
// Emits a Gap instead of the frame at each index in `gapsAt`; ends after `count` frames (never, if unset).
struct SyntheticVideo {
    std::uint32_t width = 64;
    std::uint32_t height = 48;
    PixelFormat format = PixelFormat::Rgb8;
    std::optional<std::uint64_t> count;
    std::set<std::uint64_t> gapsAt;
    std::int64_t periodNs = 0; // timestamps step by this; 0: frames stamped when made, without waiting
};

class SyntheticFrameSource final : public FrameSource {
public:
    explicit SyntheticFrameSource(SyntheticVideo video, std::int64_t startNs = 0);
    Result<SourceEvent> next(Frame& frame) override;
    std::string describe() const override { return "synthetic video"; }
    SourceStats stats() const override { return stats_; }

private:
    SyntheticVideo video_;
    std::int64_t startNs_;
    std::uint64_t index_ = 0;
    SourceStats stats_;
};

// The pixel the synthetic video has at (x, y, channel) of frame `sequence`.
std::uint8_t syntheticPixel(std::uint64_t sequence, std::uint32_t x, std::uint32_t y, std::uint32_t channel);
// Whether `frame` is exactly synthetic frame frame.sequence.
bool isSyntheticFrame(const Frame& frame);

// IMU samples at 1 kHz: gyro and accel are functions of the index.
class SyntheticImuSource final : public ImuSource {
public:
    explicit SyntheticImuSource(std::uint64_t count, std::int64_t startNs = 0)
        : count_(count)
        , startNs_(startNs) {}
    Result<SourceEvent> next(ImuSample& sample) override;
    std::string describe() const override { return "synthetic IMU"; }
    SourceStats stats() const override { return stats_; }
    static ImuSample expected(std::uint64_t index, std::int64_t startNs);

private:
    std::uint64_t count_;
    std::int64_t startNs_;
    std::uint64_t index_ = 0;
    SourceStats stats_;
};

// A 440 Hz tone at 48 kHz in chunks of 480 frames; a Gap replaces chunk `gapAt` (when set).
class SyntheticAudioSource final : public AudioSource {
public:
    SyntheticAudioSource(std::uint64_t chunks, std::optional<std::uint64_t> gapAt = {}, std::int64_t startNs = 0)
        : chunks_(chunks)
        , gapAt_(gapAt)
        , startNs_(startNs) {}
    Result<SourceEvent> next(AudioChunk& chunk) override;
    std::string describe() const override { return "synthetic tone"; }
    SourceStats stats() const override { return stats_; }
    static std::int16_t sample(std::uint64_t frameIndex);

private:
    std::uint64_t chunks_;
    std::optional<std::uint64_t> gapAt_;
    std::int64_t startNs_;
    std::uint64_t index_ = 0;
    SourceStats stats_;
};

} // namespace vkface::capture::testing
