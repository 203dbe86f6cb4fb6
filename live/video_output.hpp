// The video `vkface run` writes: each rendered avatar frame, optionally with the mouth camera's image
// beside it (scaled to the avatar's height), encoded by the renderer's VideoWriter on the video sink's
// thread. The file is opened at the first frame, when the size is known.
#pragma once

#include "capture/source.hpp"
#include "renderer/image_io.hpp"

#include <filesystem>
#include <optional>
#include <vector>

namespace vkface::live {

struct VideoFrame {
    renderer::Image avatar;
    std::optional<capture::Frame> camera; // shown beside the avatar when present
};

// The avatar (RGB or gray) with the camera frame (any capture format) to its right, scaled to the avatar's
// height (nearest pixel).
renderer::Image sideBySide(const renderer::Image& avatar, const capture::Frame& camera);
// The same into `out`, reusing its storage.
void sideBySide(const renderer::Image& avatar, const capture::Frame& camera, renderer::Image& out);

class VideoOutput {
public:
    VideoOutput(std::filesystem::path path, double fps)
        : path_(std::move(path))
        , fps_(fps) {}
    Result<void> write(const VideoFrame& frame);
    Result<void> close();
    std::uint64_t framesWritten() const { return writer_ ? writer_->framesWritten() : 0; }
    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
    double fps_;
    std::optional<renderer::VideoWriter> writer_;
    renderer::Image composed_; // the frame beside the camera, its storage kept from frame to frame
};

} // namespace vkface::live
