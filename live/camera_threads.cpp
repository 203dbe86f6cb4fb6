#include "live/camera_threads.hpp"

#include <fmt/format.h>

namespace vkface::live {

using capture::SourceEvent;

const char* cameraStateText(CameraState s) {
    switch (s) {
    case CameraState::Starting:
        return "starting";
    case CameraState::Streaming:
        return "streaming";
    case CameraState::Lost:
        return "LOST, reconnecting";
    case CameraState::Ended:
        return "ended";
    case CameraState::Failed:
        return "failed";
    }
    return "?";
}

void readCamera(capture::FrameSource& source, LatestFrame& slot, CameraThread& t, CameraHistory& history,
                const char* name, const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say) {
    capture::Frame frame;
    while (!stop.load()) {
        Result<SourceEvent> event = source.next(frame);
        if (!event) {
            t.error = std::move(event).error().context(fmt::format("the {} camera", name));
            t.state = CameraState::Failed;
            break;
        }
        if (*event == SourceEvent::End) {
            t.state = CameraState::Ended;
            break;
        }
        if (*event == SourceEvent::Gap) {
            history.lost();
            if (t.state.exchange(CameraState::Lost) != CameraState::Lost) {
                say(fmt::format("the {} camera was lost; waiting for it to come back ({})", name, source.describe()));
            }
            continue;
        }
        if (*event == SourceEvent::Idle) {
            continue;
        }
        if (t.state.exchange(CameraState::Streaming) == CameraState::Lost) {
            say(fmt::format("the {} camera is back ({})", name, source.describe()));
        }
        history.arrived(frame.timeNs);
        slot.put(frame);
    }
    slot.close();
}

std::optional<Error> readImu(capture::ImuSource& imu, HeadTracker& head, const std::atomic<bool>& stop) {
    capture::ImuSample sample;
    while (!stop.load()) {
        Result<SourceEvent> event = imu.next(sample);
        if (!event) {
            return std::move(event).error().context("the IMU");
        }
        if (*event == SourceEvent::End) {
            break;
        }
        if (*event == SourceEvent::Frame) {
            head.update(sample);
        }
    }
    return std::nullopt;
}

} // namespace vkface::live
