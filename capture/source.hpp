// What the capture module delivers: camera frames, IMU samples and audio, each behind a small source
// interface so that the live pipeline takes them alike from a V4L2 camera, an OpenCV capture, a replayed
// recording or a synthetic user.
//
// Time: every timestamp is in nanoseconds on one clock for the whole session, CLOCK_MONOTONIC (clock.hpp),
// which is also the clock of V4L2's kernel timestamps.
//
// Thread safety: a source is used by one thread at a time; different sources may run on different threads.
#pragma once

#include "core/result.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::capture {

// Pixel layouts of delivered frames, 8 bits per channel. The values equal the engine's VKFACE_PIXELS_*
// (kernels/config.h), so the pipeline passes them to the preprocess kernel unchanged.
enum class PixelFormat : std::uint32_t {
    Gray8 = 0,
    Rgb8 = 1,
    Bgr8 = 2,
    Rgba8 = 3,
    Bgra8 = 4,
};

std::uint32_t bytesPerPixel(PixelFormat format);
const char* pixelFormatName(PixelFormat format); // "gray8", "rgb8", ...
std::optional<PixelFormat> parsePixelFormat(std::string_view name);

struct Frame {
    std::int64_t timeNs = 0; // when the frame was captured (the driver's timestamp where it gives one)
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t rowBytes = 0; // bytes from one row to the next, >= width * bytesPerPixel(format)
    PixelFormat format = PixelFormat::Rgb8;
    std::uint64_t sequence = 0;       // the source's frame counter; lost frames leave holes in it
    std::uint32_t droppedBefore = 0;  // frames lost between the previous delivered frame and this one
    std::vector<std::uint8_t> pixels; // rowBytes * height bytes, row 0 first

    // Sizes `pixels` for a tightly packed image of the given shape (keeping its capacity).
    void reshape(std::uint32_t width, std::uint32_t height, PixelFormat format);
    std::span<const std::uint8_t> row(std::uint32_t y) const;
    std::span<std::uint8_t> row(std::uint32_t y);
};

// What a source's next() produced.
enum class SourceEvent {
    Frame, // the output argument holds a new frame (or sample, or chunk)
    Gap,   // the source lost its device, or a recording holds such a loss: data are missing before the next
           // item, and anything that keeps history (the networks' ring of past frames) should restart
    Idle,  // nothing arrived within the source's wait time (a stalled or reconnecting device): call again
    End,   // the stream is over for good (end of a file or recording); later calls return End again
};
const char* sourceEventName(SourceEvent event);

// Counters a source keeps from its creation.
struct SourceStats {
    std::uint64_t delivered = 0;     // items returned as SourceEvent::Frame
    std::uint64_t dropped = 0;       // items lost: sequence holes, empty and corrupt frames
    std::uint64_t emptyFrames = 0;   // frames of zero bytes (MJPEG cameras send them), skipped
    std::uint64_t corruptFrames = 0; // frames the driver flagged or that failed to decode, skipped
    std::uint64_t gaps = 0;          // device losses (SourceEvent::Gap)
    std::uint64_t reconnects = 0;    // successful reopens after a loss
};

class FrameSource {
public:
    virtual ~FrameSource() = default;
    // Waits for the next event, at most the source's wait time. On SourceEvent::Frame, `frame` holds the
    // frame (its pixel storage is reused across calls). An error means the source cannot go on.
    virtual Result<SourceEvent> next(Frame& frame) = 0;
    virtual std::string describe() const = 0;
    virtual SourceStats stats() const = 0;
};

// One inertial sample in the head's frame, after the report parser's axis mapping: x towards the subject's
// left, y up, z forward out of the face (right-handed; glTF's frame, in which the renderer's heads face +Z).
struct ImuSample {
    std::int64_t timeNs = 0;
    std::array<float, 3> gyro{};  // angular velocity, rad/s
    std::array<float, 3> accel{}; // specific force, m/s² (about +9.81 along +y when upright and still)
};

class ImuSource {
public:
    virtual ~ImuSource() = default;
    // As FrameSource::next, for one sample.
    virtual Result<SourceEvent> next(ImuSample& sample) = 0;
    virtual std::string describe() const = 0;
    virtual SourceStats stats() const = 0;
};

// Interleaved signed 16-bit PCM.
struct AudioChunk {
    std::int64_t timeNs = 0; // when the first sample was captured
    std::uint32_t sampleRate = 0;
    std::uint32_t channels = 0;
    std::vector<std::int16_t> samples; // frames * channels values
    std::size_t frames() const { return channels == 0 ? 0 : samples.size() / channels; }
};

class AudioSource {
public:
    virtual ~AudioSource() = default;
    // As FrameSource::next, for one chunk.
    virtual Result<SourceEvent> next(AudioChunk& chunk) = 0;
    virtual std::string describe() const = 0;
    virtual SourceStats stats() const = 0;
};

} // namespace vkface::capture
