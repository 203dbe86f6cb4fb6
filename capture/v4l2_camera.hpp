// A V4L2 camera as a FrameSource: negotiates the mode nearest to the request, streams through a small
// queue of mmap'ed buffers (or read() where the driver offers no streaming or no mmap), converts each frame
// to the engine's format, and survives unplugging: a lost camera (ENODEV) yields one SourceEvent::Gap,
// then the camera is looked for again with backoff, by its path and by its name and port, so a camera that
// returns as another /dev/videoN is found too. The program never needs restarting.
//
// Frames carry the kernel's timestamp (CLOCK_MONOTONIC; taken at the start or the end of the frame, as the
// driver's V4L2_BUF_FLAG_TSTAMP_SRC_* says) where the driver gives one, else the time the frame was read. Lost frames
// are counted from holes in the driver's sequence numbers, from empty frames (MJPEG cameras send frames of 0 bytes) and
// from frames flagged bad or failing to decode; all are skipped, never delivered.
#pragma once

#include "capture/backoff.hpp"
#include "capture/pixel_convert.hpp"
#include "capture/source.hpp"
#include "capture/v4l2_api.hpp"
#include "capture/v4l2_device.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vkface::capture {

struct CameraOptions {
    std::string device; // a path (/dev/video2), or part of the camera's name ("PS3 Eye", case-insensitive)
    CameraRequest request;
    std::uint32_t bufferCount = 4; // the mmap queue: enough to ride out a late reader, few enough to stay fresh
    int waitMs = 1000;             // how long next() waits before it returns SourceEvent::Idle
    BackoffOptions reconnect;
};

class V4l2Camera final : public FrameSource {
public:
    // Finds, opens and starts the camera. Fails with a message that says what to do: no such camera,
    // busy, permission denied, no usable format, neither streaming nor read() I/O. `api` must outlive it.
    static Result<std::unique_ptr<V4l2Camera>> open(V4l2Api& api, CameraOptions options);
    ~V4l2Camera() override;

    Result<SourceEvent> next(Frame& frame) override;
    std::string describe() const override;
    SourceStats stats() const override { return stats_; }

    const V4l2DeviceInfo& device() const { return info_; }
    const CameraMode& mode() const { return mode_; } // as the driver settled it
    bool usesMmap() const { return !readMode_; }
    bool connected() const { return fd_.get() >= 0; }

private:
    V4l2Camera(V4l2Api& api, CameraOptions options)
        : api_(api)
        , options_(std::move(options)) {}

    Result<void> connect(); // finds the device and starts streaming
    Result<void> start(const std::string& path);
    Result<bool> startMmap();                        // false: the driver offers no mmap streaming (fall back to read())
    void disconnect();                               // stops streaming, unmaps, closes
    Result<SourceEvent> lose(int error);             // a lost device: disconnect and report the gap
    Result<std::optional<std::string>> findDevice(); // the path of the camera now, if present
    // Waits for and handles one driver frame; Frame when `frame` holds a delivered frame.
    Result<SourceEvent> readOne(Frame& frame, int timeoutMs);
    Result<SourceEvent> deliver(const CameraPayload& payload, std::int64_t timeNs, std::optional<std::uint32_t> seq,
                                Frame& frame);

    V4l2Api& api_;
    CameraOptions options_;
    V4l2DeviceInfo info_;
    CameraMode mode_;
    std::uint32_t bytesPerLine_ = 0;
    std::uint32_t sizeImage_ = 0;
    bool readMode_ = false;
    V4l2Fd fd_;
    std::vector<V4l2Mapping> buffers_;
    std::vector<std::uint8_t> readBuffer_;
    Backoff backoff_;
    int pendingLoss_ = 0; // an errno that ended the stream after a frame was already delivered
    bool everConnected_ = false;
    std::optional<std::uint32_t> lastSequence_;
    std::uint32_t droppedSinceDelivery_ = 0;
    std::uint64_t nextSequence_ = 0;
    SourceStats stats_;
    std::string lastProblem_; // the latest skipped frame's reason, for describe()
};

} // namespace vkface::capture
