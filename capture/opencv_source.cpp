#include "capture/opencv_source.hpp"

#include "capture/clock.hpp"

#include <charconv>
#include <exception>
#include <filesystem>
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace vkface::capture {

namespace {

// OpenCV delivers BGR; the conversion to each output format (-1: none).
int conversionFromBgr(PixelFormat output) {
    switch (output) {
    case PixelFormat::Gray8:
        return cv::COLOR_BGR2GRAY;
    case PixelFormat::Rgb8:
        return cv::COLOR_BGR2RGB;
    case PixelFormat::Bgr8:
        return -1;
    case PixelFormat::Rgba8:
        return cv::COLOR_BGR2RGBA;
    case PixelFormat::Bgra8:
        return cv::COLOR_BGR2BGRA;
    }
    return -1;
}

} // namespace

struct OpenCvSource::Capture {
    cv::VideoCapture capture;
    cv::Mat image;
};

OpenCvSource::OpenCvSource(OpenCvOptions options)
    : options_(std::move(options))
    , capture_(std::make_unique<Capture>())
    , backoff_(options_.reconnect) {}
OpenCvSource::~OpenCvSource() = default;

Result<std::unique_ptr<OpenCvSource>> OpenCvSource::open(OpenCvOptions options) {
    if (options.input.empty()) {
        return makeError("no video given: pass a file, a URL or cv:N for an OpenCV camera");
    }
    std::unique_ptr<OpenCvSource> source(new OpenCvSource(std::move(options)));
    VKFACE_TRY(source->connect());
    return source;
}

Result<void> OpenCvSource::connect() {
    const std::string& input = options_.input;
    bool opened = false;
    try {
        if (input.starts_with("cv:")) {
            int index = 0;
            const char* first = input.data() + 3;
            const char* last = input.data() + input.size();
            auto [end, error] = std::from_chars(first, last, index);
            if (error != std::errc() || end != last || first == last) {
                return makeError(fmt::format("'{}' is not cv:N with a camera index N", input));
            }
            camera_ = true;
            opened = capture_->capture.open(index);
        } else {
            std::error_code ec;
            if (input.find("://") == std::string::npos && !std::filesystem::is_regular_file(input, ec)) {
                return makeError(fmt::format("no video file at {}", input));
            }
            opened = capture_->capture.open(input);
        }
    } catch (const std::exception& e) { // cv::Exception, or std::bad_alloc from its allocations
        return makeError(fmt::format("OpenCV cannot open {}: {}", input, e.what()));
    }
    if (!opened) {
        return makeError(camera_ ? fmt::format("OpenCV cannot open camera {}", input)
                                 : fmt::format("cannot open video {} (missing, or in a format OpenCV's backends "
                                               "do not read)",
                                               input));
    }
    fps_ = capture_->capture.get(cv::CAP_PROP_FPS);
    openedNs_ = monotonicNs();
    return {};
}

Result<SourceEvent> OpenCvSource::next(Frame& frame) {
    if (ended_) {
        return SourceEvent::End;
    }
    const std::int64_t deadline = monotonicNs() + options_.waitMs * kNsPerMs;
    if (!capture_->capture.isOpened() && !backoff_.retry(
                                             deadline, [this] { return connect(); }, lastProblem_, stats_.reconnects)) {
        return SourceEvent::Idle;
    }
    bool read = false;
    try {
        read = capture_->capture.read(capture_->image);
    } catch (const std::exception& e) { // cv::Exception, or std::bad_alloc from its allocations
        lastProblem_ = e.what();
    }
    if (!read || capture_->image.empty()) {
        if (!camera_) {
            ended_ = true;
            return SourceEvent::End;
        }
        lastProblem_ = "the camera stopped delivering frames; reconnecting";
        capture_->capture.release();
        backoff_.start(monotonicNs());
        ++stats_.gaps;
        return SourceEvent::Gap;
    }
    std::int64_t timeNs = monotonicNs();
    if (!camera_) {
        const double positionMs = capture_->capture.get(cv::CAP_PROP_POS_MSEC);
        const double seconds = positionMs > 0 || fps_ <= 0 ? positionMs / 1000 : static_cast<double>(sequence_) / fps_;
        timeNs = openedNs_ + static_cast<std::int64_t>(seconds * static_cast<double>(kNsPerSecond));
        if (options_.paced) {
            sleepUntilNs(timeNs);
        }
    }
    const cv::Mat& image = capture_->image;
    if (image.type() != CV_8UC3 && image.type() != CV_8UC1) {
        return makeError(fmt::format("{} delivers images of OpenCV type {}, not 8-bit colour or gray", options_.input,
                                     image.type()));
    }
    frame.reshape(static_cast<std::uint32_t>(image.cols), static_cast<std::uint32_t>(image.rows), options_.output);
    cv::Mat destination(image.rows, image.cols, CV_8UC(static_cast<int>(bytesPerPixel(options_.output))),
                        frame.pixels.data(), frame.rowBytes);
    if (image.type() == CV_8UC1) {
        if (options_.output == PixelFormat::Gray8) {
            image.copyTo(destination);
        } else {
            const bool alpha = bytesPerPixel(options_.output) == 4;
            cv::cvtColor(image, destination, alpha ? cv::COLOR_GRAY2RGBA : cv::COLOR_GRAY2RGB);
        }
    } else if (const int code = conversionFromBgr(options_.output); code < 0) {
        image.copyTo(destination);
    } else {
        cv::cvtColor(image, destination, code);
    }
    frame.timeNs = timeNs;
    frame.sequence = sequence_++;
    frame.droppedBefore = 0;
    ++stats_.delivered;
    return SourceEvent::Frame;
}

std::string OpenCvSource::describe() const {
    std::string text = fmt::format("{} through OpenCV ({}", options_.input,
                                   capture_->capture.isOpened() ? capture_->capture.getBackendName() : "closed");
    if (fps_ > 0) {
        text += fmt::format(", {:.4g} fps", fps_);
    }
    text += fmt::format(") -> {}", pixelFormatName(options_.output));
    if (!lastProblem_.empty()) {
        text += " (" + lastProblem_ + ")";
    }
    return text;
}

} // namespace vkface::capture
