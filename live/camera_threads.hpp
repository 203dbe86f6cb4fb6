// The threads that read the headset's sources while `vkface run` runs paced: one per camera, handing its
// frames to inference through a LatestFrame mailbox and saying when the camera is lost and back, and one for
// the IMU, feeding the head's orientation filter.
#pragma once

#include "capture/source.hpp"
#include "core/result.hpp"
#include "live/camera_history.hpp"
#include "live/head_tracker.hpp"
#include "live/latest_frame.hpp"

#include <atomic>
#include <functional>
#include <optional>

namespace vkface::live {

// What a camera's thread says about its camera, for the status line and the messages.
enum class CameraState { Starting, Streaming, Lost, Ended, Failed };
const char* cameraStateText(CameraState state);

struct CameraThread {
    std::atomic<CameraState> state{CameraState::Starting};
    std::optional<Error> error; // written before state becomes Failed
};

// Reads `source` into `slot` until `stop` or the source ends or fails, then closes the slot; each frame's
// arrival and each gap go to `history` first.
void readCamera(capture::FrameSource& source, LatestFrame& slot, CameraThread& thread, CameraHistory& history,
                const char* name, const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say);

// Feeds `head` from `imu` until `stop` or the IMU ends; an error is returned when it fails.
std::optional<Error> readImu(capture::ImuSource& imu, HeadTracker& head, const std::atomic<bool>& stop);

} // namespace vkface::live
