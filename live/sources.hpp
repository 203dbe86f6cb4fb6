// Where `vkface run`'s frames come from, behind one shape: the mouth camera (required), the eye camera and
// the IMU (optional), and, for a synthetic user, the truth the output is scored against. The live cameras
// (V4L2, with their reconnection) and the IMU (hidapi), a recorded session (at its own pace or as fast as it
// is read), or the synthetic user (synthetic_source.hpp) all arrive as a LiveSources.
#pragma once

#include "capture/hid_api.hpp"
#include "capture/orientation.hpp"
#include "capture/source.hpp"
#include "capture/v4l2_api.hpp"
#include "live/weights.hpp"

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace vkface::live {

struct LiveSources {
    std::shared_ptr<void> owner; // what the sources borrow (a replay's clock, a camera API); destroyed last
    std::unique_ptr<capture::FrameSource> mouth;
    std::unique_ptr<capture::FrameSource> eye; // null: the eye network sees a blank frame
    std::unique_ptr<capture::ImuSource> imu;   // null: the head stays still (or follows `head`)
    // The true weights and head rotation at a capture time, where the source knows them (synthetic user).
    std::function<std::optional<RigWeights>(std::int64_t timeNs)> truth;
    std::function<std::optional<glm::dquat>(std::int64_t timeNs)> head;
    // Sample frames of each camera without reading the sources (whose clocks start at their first read), for
    // making and warming up the model before the sources start; empty where the first live frames serve
    // (cameras, whose clock is the world's). `eye` stays empty without an eye source.
    std::function<Result<void>(capture::Frame& mouth, capture::Frame& eye)> sampleFrames;
    // True: the sources deliver at their own rate (cameras, a timed replay), and frames the pipeline is too
    // slow for are dropped. False: every frame is read in turn, as fast as the pipeline goes (--fast).
    bool paced = true;
    std::string description;
};

// A recorded session (capture/session.hpp). `fast`: as fast as it can be read, every frame processed.
Result<LiveSources> openReplaySources(const std::filesystem::path& folder, bool fast);

struct CameraSourceOptions {
    std::string mouth = "auto"; // a /dev/videoN path, part of the camera's name, or "auto": the first camera
    std::string eye;            // empty: no eye camera
    std::string imu;            // "VID:PID[:N]" or a hidraw path; empty: no IMU
};

// The headset's cameras and IMU. `v4l2` and `hid` must outlive the sources.
Result<LiveSources> openCameraSources(const CameraSourceOptions& options, capture::V4l2Api& v4l2, capture::HidApi& hid);

} // namespace vkface::live
