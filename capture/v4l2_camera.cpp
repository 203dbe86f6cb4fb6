#include "capture/v4l2_camera.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <linux/videodev2.h>
#include <numeric>
#include <sys/mman.h>
#include <utility>

namespace vkface::capture {

namespace {

bool containsIgnoringCase(std::string_view text, std::string_view part) {
    auto lower = [](std::string_view s) {
        std::string out(s);
        std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
        return out;
    };
    return lower(text).find(lower(part)) != std::string::npos;
}

std::string cameraName(const V4l2DeviceInfo& info) {
    return fmt::format("{} ({})", info.path, info.card);
}

// Why a frame was skipped, when the caller should keep waiting rather than return.
constexpr SourceEvent kSkipped = SourceEvent::Idle;

} // namespace

Result<std::unique_ptr<V4l2Camera>> V4l2Camera::open(V4l2Api& api, CameraOptions options) {
    if (options.device.empty()) {
        return makeError("no camera given: pass a device path (/dev/video0) or part of the camera's name");
    }
    if (options.bufferCount < 2) {
        return makeError("a camera needs at least 2 buffers to stream");
    }
    std::unique_ptr<V4l2Camera> camera(new V4l2Camera(api, std::move(options)));
    camera->backoff_ = Backoff(camera->options_.reconnect);
    VKFACE_TRY(camera->connect());
    camera->everConnected_ = true;
    return camera;
}

V4l2Camera::~V4l2Camera() {
    disconnect();
}

Result<std::optional<std::string>> V4l2Camera::findDevice() {
    const std::string& wanted = options_.device;
    const bool byPath = wanted.starts_with('/');
    if (byPath && !everConnected_) {
        return std::optional<std::string>(wanted);
    }
    if (everConnected_) {
        // The same camera: same name and port. A camera given by path may come back under another node.
        std::optional<Error> oldNodeProblem;
        for (const std::string& path : api_.listDevices()) {
            Result<V4l2DeviceInfo> c = queryDevice(api_, path);
            if (c && c->card == info_.card && c->busInfo == info_.busInfo) {
                return std::optional<std::string>(path);
            }
            if (!c && path == info_.path) {
                oldNodeProblem = c.error(); // busy, or no permission: say so rather than "not present"
            }
        }
        if (oldNodeProblem) {
            return *oldNodeProblem;
        }
        if (byPath) {
            return std::optional<std::string>();
        }
    }
    const std::vector<V4l2DeviceInfo> cameras = listCameras(api_);
    for (const V4l2DeviceInfo& c : cameras) {
        if (containsIgnoringCase(c.card, wanted)) {
            return std::optional<std::string>(c.path);
        }
    }
    if (everConnected_) {
        return std::optional<std::string>();
    }
    std::string found;
    for (const V4l2DeviceInfo& c : cameras) {
        found += fmt::format("{}{}", found.empty() ? "" : ", ", cameraName(c));
    }
    return makeError(fmt::format("no camera named '{}' (cameras present: {})", wanted, found.empty() ? "none" : found));
}

Result<void> V4l2Camera::connect() {
    VKFACE_ASSIGN(std::optional<std::string> path, findDevice());
    if (!path) {
        return makeError(fmt::format("camera {} is not present", cameraName(info_)));
    }
    Result<void> started = start(*path);
    if (!started) {
        disconnect();
    }
    return started;
}

Result<void> V4l2Camera::start(const std::string& path) {
    VKFACE_ASSIGN(V4l2DeviceInfo info, queryDevice(api_, path));
    VKFACE_ASSIGN(CameraMode mode, chooseMode(info, options_.request));
    const int raw = api_.open(path.c_str(), O_RDWR | O_NONBLOCK);
    if (raw < 0) {
        return v4l2OpenError(path, errno);
    }
    fd_ = V4l2Fd(api_, raw);
    info_ = std::move(info);
    const std::string name = cameraName(info_);

    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    format.fmt.pix.width = mode.width;
    format.fmt.pix.height = mode.height;
    format.fmt.pix.pixelformat = mode.fourcc;
    format.fmt.pix.field = V4L2_FIELD_NONE;
    if (retryIoctl(api_, fd_.get(), VIDIOC_S_FMT, &format) != 0) {
        if (errno == EBUSY) {
            return makeError(fmt::format("camera {} is busy: another program is streaming from it (close it)", name));
        }
        return makeError(fmt::format("camera {} refused format {} {}x{}: {}", name, fourccName(mode.fourcc), mode.width,
                                     mode.height, std::strerror(errno)));
    }
    const v4l2_pix_format& pix = format.fmt.pix;
    if (!isDecodable(pix.pixelformat) || pix.width == 0 || pix.height == 0) {
        return makeError(fmt::format("camera {} settled on format {} {}x{}, which vkface cannot decode", name,
                                     fourccName(pix.pixelformat), pix.width, pix.height));
    }
    mode_ = CameraMode{pix.pixelformat, pix.width, pix.height, mode.fps};
    bytesPerLine_ = pix.bytesperline;
    sizeImage_ = pix.sizeimage;

    if (mode.fps > 0) {
        v4l2_streamparm parm{};
        parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (retryIoctl(api_, fd_.get(), VIDIOC_G_PARM, &parm) == 0 &&
            (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
            const std::uint32_t milliHz = static_cast<std::uint32_t>(std::lround(mode.fps * 1000));
            const std::uint32_t divisor = std::gcd(1000u, milliHz);
            parm.parm.capture.timeperframe = {1000 / divisor, milliHz / divisor};
            if (retryIoctl(api_, fd_.get(), VIDIOC_S_PARM, &parm) == 0) {
                const v4l2_fract& t = parm.parm.capture.timeperframe;
                mode_.fps = t.numerator == 0 ? mode.fps : static_cast<double>(t.denominator) / t.numerator;
            }
        }
    }

    readMode_ = false;
    if (info_.streaming) {
        VKFACE_ASSIGN(bool streaming, startMmap());
        if (streaming) {
            return {};
        }
    }
    if (!info_.readWrite) {
        return makeError(fmt::format("camera {} offers neither mmap streaming nor read() I/O", name));
    }
    readMode_ = true;
    readBuffer_.resize(sizeImage_ != 0 ? sizeImage_ : static_cast<std::size_t>(pix.width) * pix.height * 4);
    return {};
}

Result<bool> V4l2Camera::startMmap() {
    const std::string name = cameraName(info_);
    v4l2_requestbuffers request{};
    request.count = options_.bufferCount;
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    if (retryIoctl(api_, fd_.get(), VIDIOC_REQBUFS, &request) != 0) {
        if (errno == EINVAL) {
            return false; // no mmap streaming here: read() is the fallback
        }
        if (errno == EBUSY) {
            return makeError(fmt::format("camera {} is busy: another program is streaming from it (close it)", name));
        }
        return makeError(fmt::format("camera {}: VIDIOC_REQBUFS failed: {}", name, std::strerror(errno)));
    }
    if (request.count == 0) {
        return false;
    }
    auto abandon = [this] {
        buffers_.clear();
        v4l2_requestbuffers none{};
        none.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        none.memory = V4L2_MEMORY_MMAP;
        retryIoctl(api_, fd_.get(), VIDIOC_REQBUFS, &none);
        return false;
    };
    for (std::uint32_t i = 0; i < request.count; ++i) {
        v4l2_buffer buffer{};
        buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        buffer.memory = V4L2_MEMORY_MMAP;
        buffer.index = i;
        if (retryIoctl(api_, fd_.get(), VIDIOC_QUERYBUF, &buffer) != 0) {
            return abandon();
        }
        void* address = api_.mmap(buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(), buffer.m.offset);
        if (address == MAP_FAILED) {
            return abandon();
        }
        buffers_.emplace_back(api_, address, buffer.length);
    }
    for (std::uint32_t i = 0; i < request.count; ++i) {
        v4l2_buffer buffer{};
        buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        buffer.memory = V4L2_MEMORY_MMAP;
        buffer.index = i;
        if (retryIoctl(api_, fd_.get(), VIDIOC_QBUF, &buffer) != 0) {
            return makeError(fmt::format("camera {}: VIDIOC_QBUF failed: {}", name, std::strerror(errno)));
        }
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (retryIoctl(api_, fd_.get(), VIDIOC_STREAMON, &type) != 0) {
        if (errno == ENOSPC) {
            return makeError(fmt::format("camera {} cannot stream: not enough USB bandwidth (plug the cameras into "
                                         "different USB ports or controllers, or ask for a smaller size or MJPEG)",
                                         name));
        }
        if (errno == EBUSY) {
            return makeError(fmt::format("camera {} is busy: another program is streaming from it (close it)", name));
        }
        return makeError(fmt::format("camera {}: VIDIOC_STREAMON failed: {}", name, std::strerror(errno)));
    }
    return true;
}

void V4l2Camera::disconnect() {
    if (!fd_) {
        return;
    }
    if (!readMode_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        retryIoctl(api_, fd_.get(), VIDIOC_STREAMOFF, &type);
        if (!buffers_.empty()) {
            buffers_.clear();
            v4l2_requestbuffers none{};
            none.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            none.memory = V4L2_MEMORY_MMAP;
            retryIoctl(api_, fd_.get(), VIDIOC_REQBUFS, &none);
        }
    }
    fd_.reset();
}

Result<SourceEvent> V4l2Camera::lose(int error) {
    lastProblem_ = fmt::format("lost the camera ({}); reconnecting", std::strerror(error));
    disconnect();
    ++stats_.gaps;
    lastSequence_.reset();
    backoff_.start(monotonicNs());
    return SourceEvent::Gap;
}

Result<SourceEvent> V4l2Camera::next(Frame& frame) {
    const std::int64_t deadline = monotonicNs() + options_.waitMs * kNsPerMs;
    if (pendingLoss_ != 0) {
        return lose(std::exchange(pendingLoss_, 0));
    }
    for (;;) {
        if (!fd_ && !backoff_.retry(
                        deadline, [this] { return connect(); }, lastProblem_, stats_.reconnects)) {
            return SourceEvent::Idle;
        }
        const std::int64_t now = monotonicNs();
        const int remainingMs = static_cast<int>(std::max<std::int64_t>(0, (deadline - now) / kNsPerMs));
        VKFACE_ASSIGN(SourceEvent event, readOne(frame, remainingMs));
        if (event != kSkipped || monotonicNs() >= deadline) {
            return event;
        }
    }
}

Result<SourceEvent> V4l2Camera::readOne(Frame& frame, int timeoutMs) {
    pollfd p{fd_.get(), POLLIN, 0};
    const int ready = api_.poll(&p, 1, timeoutMs);
    if (ready < 0) {
        return errno == EINTR ? kSkipped : lose(errno);
    }
    if (ready == 0) {
        return kSkipped;
    }
    if (readMode_) {
        const ssize_t n = api_.read(fd_.get(), readBuffer_.data(), readBuffer_.size());
        if (n < 0) {
            return (errno == EAGAIN || errno == EINTR) ? kSkipped : lose(errno);
        }
        CameraPayload payload{
            mode_.fourcc, mode_.width, mode_.height, bytesPerLine_, {readBuffer_.data(), static_cast<std::size_t>(n)}};
        return deliver(payload, monotonicNs(), std::nullopt, frame);
    }
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    if (retryIoctl(api_, fd_.get(), VIDIOC_DQBUF, &buffer) != 0) {
        return errno == EAGAIN ? kSkipped : lose(errno);
    }
    if (buffer.index >= buffers_.size()) {
        return lose(EIO);
    }
    const V4l2Mapping& mapping = buffers_[buffer.index];
    const std::size_t used = std::min<std::size_t>(buffer.bytesused, mapping.size());
    std::int64_t timeNs = timevalNs(buffer.timestamp);
    if ((buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC || timeNs == 0) {
        timeNs = monotonicNs();
    }
    SourceEvent event = kSkipped;
    if ((buffer.flags & V4L2_BUF_FLAG_ERROR) != 0) {
        ++stats_.corruptFrames;
        ++stats_.dropped;
        ++droppedSinceDelivery_;
        ++nextSequence_;
        lastSequence_ = buffer.sequence;
        lastProblem_ = "the driver flagged a frame as corrupt";
    } else {
        CameraPayload payload{mode_.fourcc, mode_.width, mode_.height, bytesPerLine_, {mapping.data(), used}};
        VKFACE_ASSIGN(event, deliver(payload, timeNs, buffer.sequence, frame));
    }
    if (retryIoctl(api_, fd_.get(), VIDIOC_QBUF, &buffer) != 0) {
        const int error = errno;
        if (event == SourceEvent::Frame) {
            pendingLoss_ = error; // the frame was copied out already: the loss shows on the next call
            return event;
        }
        return lose(error);
    }
    return event;
}

Result<SourceEvent> V4l2Camera::deliver(const CameraPayload& payload, std::int64_t timeNs,
                                        std::optional<std::uint32_t> seq, Frame& frame) {
    if (seq && lastSequence_ && *seq > *lastSequence_) {
        const std::uint32_t holes = *seq - *lastSequence_ - 1;
        stats_.dropped += holes;
        droppedSinceDelivery_ += holes;
        nextSequence_ += holes;
    }
    if (seq) {
        lastSequence_ = seq;
    }
    if (payload.bytes.empty()) {
        ++stats_.emptyFrames;
        ++stats_.dropped;
        ++droppedSinceDelivery_;
        ++nextSequence_;
        lastProblem_ = "the camera sent an empty frame";
        return kSkipped;
    }
    Result<void> converted = convertPayload(payload, options_.request.output, frame);
    if (!converted) {
        ++stats_.corruptFrames;
        ++stats_.dropped;
        ++droppedSinceDelivery_;
        ++nextSequence_;
        lastProblem_ = converted.error().message;
        return kSkipped;
    }
    frame.timeNs = timeNs;
    frame.sequence = nextSequence_++;
    frame.droppedBefore = droppedSinceDelivery_;
    droppedSinceDelivery_ = 0;
    ++stats_.delivered;
    return SourceEvent::Frame;
}

std::string V4l2Camera::describe() const {
    std::string text =
        fmt::format("{}: {} {}x{}", cameraName(info_), fourccName(mode_.fourcc), mode_.width, mode_.height);
    if (mode_.fps > 0) {
        text += fmt::format(" @ {:.4g} fps", mode_.fps);
    }
    text += readMode_ ? ", read() I/O" : ", mmap streaming";
    text += fmt::format(" -> {}", pixelFormatName(options_.request.output));
    if (!fd_) {
        text += " [disconnected]";
    }
    if (!lastProblem_.empty()) {
        text += " (" + lastProblem_ + ")";
    }
    return text;
}

} // namespace vkface::capture
