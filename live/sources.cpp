#include "live/sources.hpp"

#include "capture/hid_imu.hpp"
#include "capture/replay.hpp"
#include "capture/v4l2_camera.hpp"

#include <fmt/format.h>

namespace vkface::live {

Result<LiveSources> openReplaySources(const std::filesystem::path& folder, bool fast) {
    VKFACE_ASSIGN(std::unique_ptr<capture::Replay> replay, capture::openReplay(folder, {.speed = fast ? 0.0 : 1.0}));
    if (!replay->mouth) {
        return makeError(
            fmt::format("the session {} has no mouth camera stream, which `vkface run` needs", folder.string()));
    }
    LiveSources s;
    s.mouth = std::move(replay->mouth);
    s.eye = std::move(replay->eye);
    s.imu = std::move(replay->imu);
    s.paced = !fast;
    s.description = fmt::format("the recorded session {} ({}{})", folder.string(),
                                replay->session.complete() ? "complete" : "interrupted, up to its last whole record",
                                fast ? ", as fast as it is read" : ", at its recorded pace");
    s.owner = std::shared_ptr<capture::Replay>(std::move(replay)); // its clock outlives the sources
    s.sampleFrames = [folder](capture::Frame& mouth, capture::Frame& eye) -> Result<void> {
        // A second reading of the session, so that the replay's own clock starts only with the run.
        VKFACE_ASSIGN(std::unique_ptr<capture::Replay> probe, capture::openReplay(folder, {.speed = 0.0}));
        for (auto [source, frame] : {std::pair{probe->mouth.get(), &mouth}, std::pair{probe->eye.get(), &eye}}) {
            while (source) {
                VKFACE_ASSIGN(capture::SourceEvent e, source->next(*frame));
                if (e == capture::SourceEvent::Frame || e == capture::SourceEvent::End) {
                    break;
                }
            }
        }
        return {};
    };
    return s;
}

namespace {

Result<std::unique_ptr<capture::V4l2Camera>> openCamera(capture::V4l2Api& api, std::string device,
                                                        capture::CameraRequest request, const char* role) {
    if (device == "auto") {
        const std::vector<capture::V4l2DeviceInfo> cameras = capture::listCameras(api);
        if (cameras.empty()) {
            return makeError(fmt::format("no camera found for the {} camera; connect it, name it with --{} "
                                         "/dev/videoN (`vkface cameras` lists them), or run without hardware: "
                                         "`vkface run` alone plays the synthetic user, `--replay DIR` a recording",
                                         role, role));
        }
        device = cameras.front().path;
    }
    capture::CameraOptions options;
    options.device = device;
    options.request = request;
    options.waitMs = 200; // the status line shows a stalled or reconnecting camera within a fraction of a second
    Result<std::unique_ptr<capture::V4l2Camera>> camera = capture::V4l2Camera::open(api, options);
    if (!camera) {
        return std::move(camera).error().context(fmt::format("the {} camera", role));
    }
    return camera;
}

} // namespace

Result<LiveSources> openCameraSources(const CameraSourceOptions& o, capture::V4l2Api& v4l2, capture::HidApi& hid) {
    LiveSources s;
    VKFACE_ASSIGN(s.mouth, openCamera(v4l2, o.mouth, capture::mouthCameraRequest(), "mouth"));
    s.description = "cameras: mouth " + s.mouth->describe();
    if (!o.eye.empty()) {
        VKFACE_ASSIGN(s.eye, openCamera(v4l2, o.eye, capture::eyeCameraRequest(), "eye"));
        s.description += ", eye " + s.eye->describe();
    }
    if (!o.imu.empty()) {
        Result<std::unique_ptr<capture::HidImu>> imu = capture::HidImu::open(hid, {.device = o.imu});
        if (!imu) {
            return std::move(imu).error().context("the IMU");
        }
        s.imu = std::move(imu).value();
        s.description += ", IMU " + s.imu->describe();
    }
    s.paced = true;
    return s;
}

} // namespace vkface::live
