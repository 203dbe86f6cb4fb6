#include "capture/v4l2_device.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <linux/videodev2.h>
#include <tuple>

namespace vkface::capture {

namespace {

std::string fixedString(const __u8* text, std::size_t size) {
    const char* chars = reinterpret_cast<const char*>(text);
    return std::string(chars, strnlen(chars, size));
}

// Rank of a camera format for an output format: lower costs less to convert (and keeps more quality).
double formatCost(std::uint32_t fourcc, PixelFormat output) {
    const bool gray = output == PixelFormat::Gray8;
    switch (fourcc) {
    case V4L2_PIX_FMT_GREY:
        return gray ? 0 : 3;
    case V4L2_PIX_FMT_YUYV:
    case V4L2_PIX_FMT_UYVY:
        return 1;
    case V4L2_PIX_FMT_RGB24:
    case V4L2_PIX_FMT_BGR24:
        return gray ? 2 : 0;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG:
        return gray ? 3 : 2;
    default:
        return 100;
    }
}

// Frame sizes to try within a stepwise or continuous range: its ends and the common sizes inside it.
std::vector<std::pair<std::uint32_t, std::uint32_t>> sizesInRange(const v4l2_frmsize_stepwise& s) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes{{s.min_width, s.min_height}};
    constexpr std::pair<std::uint32_t, std::uint32_t> kCommon[] = {{320, 240}, {640, 480}, {1280, 720}};
    for (auto [w, h] : kCommon) {
        const bool inside = w >= s.min_width && w <= s.max_width && h >= s.min_height && h <= s.max_height;
        const bool aligned = (s.step_width == 0 || (w - s.min_width) % s.step_width == 0) &&
                             (s.step_height == 0 || (h - s.min_height) % s.step_height == 0);
        if (inside && aligned) {
            sizes.emplace_back(w, h);
        }
    }
    sizes.emplace_back(s.max_width, s.max_height);
    return sizes;
}

double fpsOf(const v4l2_fract& interval) {
    return interval.numerator == 0 ? 0 : static_cast<double>(interval.denominator) / interval.numerator;
}

std::vector<V4l2FrameRates> queryRates(V4l2Api& api, int fd, std::uint32_t fourcc, std::uint32_t w, std::uint32_t h) {
    std::vector<V4l2FrameRates> rates;
    for (std::uint32_t index = 0;; ++index) {
        v4l2_frmivalenum e{};
        e.index = index;
        e.pixel_format = fourcc;
        e.width = w;
        e.height = h;
        if (retryIoctl(api, fd, VIDIOC_ENUM_FRAMEINTERVALS, &e) != 0) {
            break;
        }
        if (e.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
            const double fps = fpsOf(e.discrete);
            rates.push_back({fps, fps});
        } else {
            // The longest interval is the slowest rate.
            rates.push_back({fpsOf(e.stepwise.max), fpsOf(e.stepwise.min)});
            break;
        }
    }
    return rates;
}

std::vector<V4l2FrameSize> querySizes(V4l2Api& api, int fd, std::uint32_t fourcc) {
    std::vector<V4l2FrameSize> sizes;
    for (std::uint32_t index = 0;; ++index) {
        v4l2_frmsizeenum e{};
        e.index = index;
        e.pixel_format = fourcc;
        if (retryIoctl(api, fd, VIDIOC_ENUM_FRAMESIZES, &e) != 0) {
            break;
        }
        if (e.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
            sizes.push_back({e.discrete.width, e.discrete.height, {}});
        } else {
            for (auto [w, h] : sizesInRange(e.stepwise)) {
                sizes.push_back({w, h, {}});
            }
            break;
        }
    }
    for (V4l2FrameSize& size : sizes) {
        size.rates = queryRates(api, fd, fourcc, size.width, size.height);
    }
    return sizes;
}

} // namespace

std::string fourccName(std::uint32_t fourcc) {
    std::string name;
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
        name += (c >= 32 && c < 127) ? c : '?';
    }
    while (!name.empty() && name.back() == ' ') {
        name.pop_back();
    }
    return name;
}

CameraRequest mouthCameraRequest() {
    return {640, 480, 30, PixelFormat::Rgb8};
}
CameraRequest eyeCameraRequest() {
    return {320, 240, 60, PixelFormat::Gray8};
}

bool isDecodable(std::uint32_t fourcc) {
    return formatCost(fourcc, PixelFormat::Rgb8) < 100;
}

Error v4l2OpenError(const std::string& path, int error) {
    switch (error) {
    case EBUSY:
        return makeError(
            fmt::format("camera {} is busy: another program is using it (close it; `fuser {}` names it)", path, path));
    case EACCES:
    case EPERM:
        return makeError(fmt::format("permission denied opening camera {}: add your user to the 'video' group "
                                     "(sudo usermod -aG video $USER) and log in again",
                                     path));
    case ENOENT:
    case ENODEV:
    case ENXIO:
        return makeError(fmt::format("no camera at {} (is it plugged in? `vkface cameras` lists the cameras)", path));
    default:
        return makeError(fmt::format("cannot open camera {}: {}", path, std::strerror(error)));
    }
}

Result<V4l2DeviceInfo> queryDevice(V4l2Api& api, const std::string& path) {
    const int raw = api.open(path.c_str(), O_RDWR | O_NONBLOCK);
    if (raw < 0) {
        return v4l2OpenError(path, errno);
    }
    V4l2Fd fd(api, raw);
    v4l2_capability cap{};
    if (retryIoctl(api, fd.get(), VIDIOC_QUERYCAP, &cap) != 0) {
        return makeError(fmt::format("{} is not a V4L2 device (VIDIOC_QUERYCAP: {})", path, std::strerror(errno)));
    }
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    V4l2DeviceInfo info;
    info.path = path;
    info.card = fixedString(cap.card, sizeof(cap.card));
    info.driver = fixedString(cap.driver, sizeof(cap.driver));
    info.busInfo = fixedString(cap.bus_info, sizeof(cap.bus_info));
    info.streaming = (caps & V4L2_CAP_STREAMING) != 0;
    info.readWrite = (caps & V4L2_CAP_READWRITE) != 0;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0) {
        const char* what = (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) ? "a multi-planar capture device, which vkface "
                                                                    "does not read"
                                                                  : "not a video capture device";
        return makeError(fmt::format("{} ({}) is {}", path, info.card, what));
    }
    for (std::uint32_t index = 0;; ++index) {
        v4l2_fmtdesc desc{};
        desc.index = index;
        desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (retryIoctl(api, fd.get(), VIDIOC_ENUM_FMT, &desc) != 0) {
            break;
        }
        V4l2Format format;
        format.fourcc = desc.pixelformat;
        format.description = fixedString(desc.description, sizeof(desc.description));
        format.compressed = (desc.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
        format.emulated = (desc.flags & V4L2_FMT_FLAG_EMULATED) != 0;
        format.sizes = querySizes(api, fd.get(), desc.pixelformat);
        info.formats.push_back(std::move(format));
    }
    return info;
}

std::vector<V4l2DeviceInfo> listCameras(V4l2Api& api) {
    std::vector<V4l2DeviceInfo> cameras;
    for (const std::string& path : api.listDevices()) {
        Result<V4l2DeviceInfo> info = queryDevice(api, path);
        if (info) {
            cameras.push_back(std::move(info).value());
        }
    }
    return cameras;
}

Result<CameraMode> chooseMode(const V4l2DeviceInfo& device, const CameraRequest& request) {
    VKFACE_CHECK(request.width > 0 && request.height > 0 && request.fps > 0);
    using Cost = std::tuple<double, double, double>;
    std::optional<std::pair<Cost, CameraMode>> best;
    const double wantArea = static_cast<double>(request.width) * request.height;
    const double wantAspect = static_cast<double>(request.width) / request.height;
    for (const V4l2Format& format : device.formats) {
        if (!isDecodable(format.fourcc)) {
            continue;
        }
        const double fCost = formatCost(format.fourcc, request.output) + (format.emulated ? 0.5 : 0);
        for (const V4l2FrameSize& size : format.sizes) {
            if (size.width == 0 || size.height == 0) {
                continue;
            }
            const double area = static_cast<double>(size.width) * size.height;
            double sCost = std::abs(std::log(area / wantArea)) +
                           0.5 * std::abs(std::log(static_cast<double>(size.width) / size.height / wantAspect));
            if (area < wantArea) {
                sCost += 1e-6;
            }
            double rCost = 1.0; // a size without enumerated rates ranks behind one whose rate is known
            double fps = 0;
            for (const V4l2FrameRates& r : size.rates) {
                double cost = 0;
                double chosen = request.fps;
                if (request.fps < r.minFps || request.fps > r.maxFps) {
                    chosen = request.fps < r.minFps ? r.minFps : r.maxFps;
                    cost = std::abs(std::log(chosen / request.fps)) + (chosen < request.fps ? 1e-6 : 0);
                }
                if (chosen > 0 && cost < rCost) {
                    rCost = cost;
                    fps = chosen;
                }
            }
            auto round = [](double v) { return std::round(v * 1e9) / 1e9; };
            Cost cost{round(sCost), round(rCost), fCost};
            if (!best || cost < best->first) {
                best = {cost, CameraMode{format.fourcc, size.width, size.height, fps}};
            }
        }
    }
    if (!best) {
        std::string offered;
        for (const V4l2Format& format : device.formats) {
            offered += (offered.empty() ? "" : ", ") + fourccName(format.fourcc);
        }
        return makeError(fmt::format("camera {} ({}) offers no format vkface decodes (it offers: {}; vkface reads "
                                     "YUYV, UYVY, MJPG, JPEG, GREY, RGB3, BGR3); try --libv4l2, which converts "
                                     "more formats",
                                     device.path, device.card, offered.empty() ? "none" : offered));
    }
    return best->second;
}

} // namespace vkface::capture
