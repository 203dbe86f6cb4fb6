#include "tests/capture/fakes.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <unistd.h>
#include <vector>

namespace vkface::capture::testing {

ssize_t FullDisk::writev(int fd, const iovec* parts, int count) {
    if (written_ >= budget_) {
        errno = ENOSPC;
        return -1;
    }
    std::vector<iovec> allowed;
    std::size_t left = budget_ - written_;
    for (int i = 0; i < count && left > 0; ++i) {
        const std::size_t n = std::min(left, parts[i].iov_len);
        allowed.push_back({parts[i].iov_base, n});
        left -= n;
    }
    const ssize_t n = ::writev(fd, allowed.data(), static_cast<int>(allowed.size()));
    written_ += n > 0 ? static_cast<std::size_t>(n) : 0;
    return n;
}

int FullDisk::fdatasync(int fd) {
    ++syncs_;
    return ::fdatasync(fd);
}

int FullDisk::ftruncate(int fd, off_t length) {
    return ::ftruncate(fd, length);
}

std::uint8_t syntheticPixel(std::uint64_t sequence, std::uint32_t x, std::uint32_t y, std::uint32_t channel) {
    return static_cast<std::uint8_t>((sequence * 7 + x * 3 + y * 5 + channel * 11 + (x * y) % 13) & 0xff);
}

bool isSyntheticFrame(const Frame& frame) {
    const std::uint32_t channels = bytesPerPixel(frame.format);
    for (std::uint32_t y = 0; y < frame.height; ++y) {
        std::span<const std::uint8_t> row = frame.row(y);
        for (std::uint32_t x = 0; x < frame.width; ++x) {
            for (std::uint32_t c = 0; c < channels; ++c) {
                if (row[x * channels + c] != syntheticPixel(frame.sequence, x, y, c)) {
                    return false;
                }
            }
        }
    }
    return true;
}

SyntheticFrameSource::SyntheticFrameSource(SyntheticVideo video, std::int64_t startNs)
    : video_(std::move(video))
    , startNs_(startNs) {}

Result<SourceEvent> SyntheticFrameSource::next(Frame& frame) {
    if (video_.count && index_ >= *video_.count) {
        return SourceEvent::End;
    }
    const std::uint64_t index = index_++;
    if (video_.gapsAt.count(index) != 0) {
        ++stats_.gaps;
        return SourceEvent::Gap;
    }
    frame.reshape(video_.width, video_.height, video_.format);
    const std::uint32_t channels = bytesPerPixel(video_.format);
    for (std::uint32_t y = 0; y < frame.height; ++y) {
        std::span<std::uint8_t> row = frame.row(y);
        for (std::uint32_t x = 0; x < frame.width; ++x) {
            for (std::uint32_t c = 0; c < channels; ++c) {
                row[x * channels + c] = syntheticPixel(index, x, y, c);
            }
        }
    }
    frame.sequence = index;
    frame.droppedBefore = static_cast<std::uint32_t>(index % 3 == 2);
    frame.timeNs = video_.periodNs > 0 ? startNs_ + static_cast<std::int64_t>(index) * video_.periodNs : monotonicNs();
    ++stats_.delivered;
    return SourceEvent::Frame;
}

ImuSample SyntheticImuSource::expected(std::uint64_t index, std::int64_t startNs) {
    const float t = static_cast<float>(index) * 1e-3f;
    return {startNs + static_cast<std::int64_t>(index) * kNsPerMs,
            {0.1f * t, -0.2f * t, 0.05f},
            {0.5f, 9.7f + 0.001f * static_cast<float>(index % 7), -0.25f}};
}

Result<SourceEvent> SyntheticImuSource::next(ImuSample& sample) {
    if (index_ >= count_) {
        return SourceEvent::End;
    }
    sample = expected(index_++, startNs_);
    ++stats_.delivered;
    return SourceEvent::Frame;
}

std::int16_t SyntheticAudioSource::sample(std::uint64_t frameIndex) {
    const double t = static_cast<double>(frameIndex) / 48000.0;
    return static_cast<std::int16_t>(std::lround(12000.0 * std::sin(2 * std::numbers::pi * 440.0 * t)));
}

Result<SourceEvent> SyntheticAudioSource::next(AudioChunk& chunk) {
    constexpr std::uint64_t kFrames = 480;
    if (index_ >= chunks_) {
        return SourceEvent::End;
    }
    const std::uint64_t index = index_++;
    if (gapAt_ && *gapAt_ == index) {
        ++stats_.gaps;
        return SourceEvent::Gap;
    }
    chunk.sampleRate = 48000;
    chunk.channels = 1;
    chunk.timeNs = startNs_ + static_cast<std::int64_t>(index) * 10 * kNsPerMs;
    chunk.samples.resize(kFrames);
    for (std::uint64_t i = 0; i < kFrames; ++i) {
        chunk.samples[i] = sample(index * kFrames + i);
    }
    ++stats_.delivered;
    return SourceEvent::Frame;
}

} // namespace vkface::capture::testing
