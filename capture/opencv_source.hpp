// A video file, or a camera that V4L2 cannot open (a network stream, a camera behind another OpenCV
// backend), read with OpenCV's VideoCapture as a FrameSource.
//
// Files: frames are stamped at the session-clock time the source was opened plus their position in the
// file, and come at the file's frame rate (or as fast as they are read, when `paced` is false); the end of
// the file is SourceEvent::End. Cameras: frames are stamped when read; a camera that stops delivering
// yields one SourceEvent::Gap and is reopened with backoff.
#pragma once

#include "capture/backoff.hpp"
#include "capture/source.hpp"

#include <memory>
#include <string>

namespace vkface::capture {

struct OpenCvOptions {
    std::string input;                      // a file path or URL, or "cv:N" for OpenCV camera index N
    PixelFormat output = PixelFormat::Rgb8; // Gray8, Rgb8, Bgr8, Rgba8 or Bgra8
    bool paced = true;                      // files: deliver at the file's frame rate
    int waitMs = 1000;
    BackoffOptions reconnect;
};

class OpenCvSource final : public FrameSource {
public:
    static Result<std::unique_ptr<OpenCvSource>> open(OpenCvOptions options);
    ~OpenCvSource() override;

    Result<SourceEvent> next(Frame& frame) override;
    std::string describe() const override;
    SourceStats stats() const override { return stats_; }
    double fps() const { return fps_; }

private:
    struct Capture;
    explicit OpenCvSource(OpenCvOptions options);
    Result<void> connect();

    OpenCvOptions options_;
    std::unique_ptr<Capture> capture_;
    bool camera_ = false;
    double fps_ = 0;
    std::int64_t openedNs_ = 0;
    Backoff backoff_;
    bool ended_ = false;
    std::uint64_t sequence_ = 0;
    SourceStats stats_;
    std::string lastProblem_;
};

} // namespace vkface::capture
