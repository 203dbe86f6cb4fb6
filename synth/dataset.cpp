#include "synth/dataset.hpp"

#include "core/check.hpp"
#include "core/files.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fcntl.h>
#include <mutex>
#include <thread>
#include <unistd.h>

namespace vkface::synth {

namespace fs = std::filesystem;

namespace {

constexpr int kPngLevel = 6; // zlib's default: at 96x72 the encode costs a fraction of the render
constexpr std::array<Camera, 2> kCameras = {Camera::Mouth, Camera::Eye};
constexpr double kSequenceGap = 1.0; // seconds between sequences on the dataset's clock

int slot(Camera camera) {
    return static_cast<int>(camera);
}

std::string ioFailure(const fs::path& path, const char* what, int error) {
    std::string text = fmt::format("{} {} failed: {}", what, path.string(), std::strerror(error));
    if (error == ENOSPC || error == EDQUOT || error == EFBIG) {
        text += " (the disk is full, or the file size limit reached)";
    }
    return text;
}

// A plain write of a whole file: frames need no rename each, since dataset.json says "complete" only after
// every frame is on the disk.
Result<void> writeWhole(const fs::path& path, std::span<const std::uint8_t> bytes) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        return makeError(ioFailure(path, "creating", errno));
    }
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            const int error = n < 0 ? errno : ENOSPC;
            ::close(fd);
            return makeError(ioFailure(path, "writing", error));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::close(fd) != 0) {
        return makeError(ioFailure(path, "closing", errno));
    }
    return {};
}

nlohmann::json sequenceJson(const Sequence& s) {
    nlohmann::json j{{"identity", s.identity}, {"heldOut", s.split == Split::HeldOut},
                     {"session", s.session},   {"start", s.start},
                     {"duration", s.duration}, {"about", s.about}};
    for (Camera c : kCameras) {
        j[cameraName(c)] = {{"first", s.first[slot(c)]}, {"frames", s.frames[slot(c)]}};
    }
    return j;
}

} // namespace

StoredLayout storedLayout(Camera) {
    return {};
}
std::uint32_t storedChannels(Camera camera) {
    return camera == Camera::Mouth ? 3 : 1;
}
double cameraFps(Camera camera) {
    return camera == Camera::Mouth ? kMouthFps : kEyeFps;
}
std::string frameFileName(std::uint64_t index) {
    return fmt::format("{:06}.png", index);
}

std::uint64_t framesOver(Camera camera, double duration) {
    return duration <= 0 ? 0 : static_cast<std::uint64_t>(std::ceil(duration * cameraFps(camera) - 1e-9));
}

HeadsetOptions storedHeadsetOptions(std::uint32_t session) {
    HeadsetOptions o;
    for (Camera c : kCameras) {
        const StoredLayout l = storedLayout(c);
        (c == Camera::Mouth ? o.mouth : o.eye) = {l.width, l.height, l.fieldScale()};
    }
    o.session = session;
    return o;
}

// ---- writing ----

// Encodes and writes frames on its own thread, so the caller's next render overlaps this one's encode.
struct DatasetWriter::Encoder {
    struct Job {
        fs::path path;
        Camera camera = Camera::Mouth;
        std::uint64_t index = 0;
        renderer::Image image;
    };

    explicit Encoder(std::size_t capacity)
        : capacity_(std::max<std::size_t>(capacity, 1))
        , thread_([this] { run(); }) {}
    ~Encoder() { stop(); }

    void push(Job job) {
        std::unique_lock lock(mutex_);
        spaceFree_.wait(lock, [&] { return queue_.size() < capacity_; });
        queue_.push_back(std::move(job));
        jobReady_.notify_one();
    }
    // Waits for every job pushed so far; the first error any met, if one did.
    std::optional<std::string> drain() {
        std::unique_lock lock(mutex_);
        spaceFree_.wait(lock, [&] { return queue_.empty() && !busy_; });
        return error_;
    }
    std::optional<std::string> error() {
        std::lock_guard lock(mutex_);
        return error_;
    }
    std::vector<std::uint64_t>& sizes(Camera camera) { return sizes_[slot(camera)]; }
    void stop() {
        {
            std::lock_guard lock(mutex_);
            stopping_ = true;
            jobReady_.notify_all();
        }
        if (thread_.joinable()) {
            thread_.join();
        }
    }

private:
    void run() {
        std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, kPngLevel};
        std::vector<std::uint8_t> bytes;
        while (true) {
            Job job;
            {
                std::unique_lock lock(mutex_);
                jobReady_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
                if (queue_.empty()) {
                    return;
                }
                job = std::move(queue_.front());
                queue_.pop_front();
                busy_ = true;
                if (error_) { // after a failure, drop the rest: the dataset is already marked incomplete
                    busy_ = false;
                    spaceFree_.notify_all();
                    continue;
                }
            }
            Result<void> written = encode(job, params, bytes);
            std::lock_guard lock(mutex_);
            if (written) {
                std::vector<std::uint64_t>& sizes = sizes_[slot(job.camera)];
                if (sizes.size() <= job.index) {
                    sizes.resize(job.index + 1, 0);
                }
                sizes[job.index] = bytes.size();
            } else if (!error_) {
                error_ = written.error().message;
            }
            busy_ = false;
            spaceFree_.notify_all();
        }
    }

    static Result<void> encode(const Job& job, const std::vector<int>& params, std::vector<std::uint8_t>& bytes) {
        const renderer::Image& image = job.image;
        cv::Mat pixels(static_cast<int>(image.height), static_cast<int>(image.width),
                       image.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
        cv::Mat ordered;
        if (image.channels == 3) {
            cv::cvtColor(pixels, ordered, cv::COLOR_RGB2BGR);
        } else {
            ordered = pixels;
        }
        bytes.clear();
        if (!cv::imencode(".png", ordered, bytes, params)) {
            return makeError(fmt::format("encoding {} as PNG failed", job.path.string()));
        }
        return writeWhole(job.path, bytes);
    }

    std::size_t capacity_;
    std::mutex mutex_;
    std::condition_variable jobReady_, spaceFree_;
    std::deque<Job> queue_;
    bool busy_ = false;
    bool stopping_ = false;
    std::optional<std::string> error_;
    std::array<std::vector<std::uint64_t>, 2> sizes_;
    std::thread thread_; // last: started once everything it uses exists
};

DatasetWriter::~DatasetWriter() = default;

Result<std::unique_ptr<DatasetWriter>> DatasetWriter::create(const fs::path& folder, const DatasetOptions& options) {
    if (!options.mouth && !options.eye) {
        return makeError("a dataset needs the mouth camera, the eye camera or both");
    }
    std::error_code ec;
    if (fs::exists(folder, ec)) {
        if (!options.force) {
            return makeError(fmt::format("{} exists already: choose another output folder, or give --force to "
                                         "replace it",
                                         folder.string()));
        }
        fs::remove_all(folder, ec);
        if (ec) {
            return makeError(fmt::format("cannot remove {} to replace it: {}", folder.string(), ec.message()));
        }
    }
    auto writer = std::unique_ptr<DatasetWriter>(new DatasetWriter());
    writer->folder_ = folder;
    writer->options_ = options;
    for (Camera c : kCameras) {
        if (writer->has(c)) {
            fs::create_directories(folder / cameraName(c), ec);
            if (ec) {
                return makeError(fmt::format("cannot create {}: {}", (folder / cameraName(c)).string(), ec.message()));
            }
            writer->labels_[slot(c)] = rig::LabelTable::wholeRig();
        }
    }
    VKFACE_TRY(writer->writeDescription(false, "being written"));
    writer->encoder_ = std::make_unique<Encoder>(options.queueFrames);
    return writer;
}

std::uint64_t DatasetWriter::frames(Camera camera) const {
    return labels_[slot(camera)].rows();
}

Result<void> DatasetWriter::fail(Error error) {
    if (!failure_) {
        failure_ = error.message;
        if (encoder_) {
            encoder_->drain();
        }
        // Best effort: the description already says "complete": false; this adds why.
        (void)writeDescription(false, error.message);
    }
    return makeError(
        fmt::format("{}; the dataset in {} is incomplete (its dataset.json says so)", error.message, folder_.string()));
}

Result<void> DatasetWriter::beginSequence(Sequence sequence) {
    VKFACE_CHECK(!open_ && !finished_);
    if (failure_) {
        return makeError(*failure_);
    }
    sequence.start = sequences_.empty() ? 0.0 : sequences_.back().start + sequences_.back().duration + kSequenceGap;
    for (Camera c : kCameras) {
        sequence.first[slot(c)] = frames(c);
        sequence.frames[slot(c)] = 0;
    }
    open_ = std::move(sequence);
    return {};
}

Result<void> DatasetWriter::addFrame(Camera camera, double time, renderer::Image image, const Weights& weights,
                                     float neutral, std::optional<renderer::Gaze> gaze) {
    VKFACE_CHECK(open_ && has(camera));
    if (failure_) {
        return makeError(*failure_);
    }
    if (std::optional<std::string> error = encoder_->error()) {
        return fail(Error{*error});
    }
    const StoredLayout layout = storedLayout(camera);
    VKFACE_CHECK(image.width == layout.width && image.height == layout.height &&
                 image.channels == storedChannels(camera));
    const std::uint64_t index = frames(camera);
    labels_[slot(camera)].append(static_cast<long>(index), open_->start + time, weights, neutral);
    if (camera == Camera::Eye) {
        gazeKnown_ = gazeKnown_ && gaze.has_value();
        if (gazeKnown_) {
            gazeRows_ += fmt::format("{},{:.6f},{:.3f},{:.3f}\n", index, open_->start + time, glm::degrees(gaze->yaw),
                                     glm::degrees(gaze->pitch));
        }
    }
    ++open_->frames[slot(camera)];
    open_->duration = std::max(open_->duration, time);
    encoder_->push({folder_ / cameraName(camera) / frameFileName(index), camera, index, std::move(image)});
    return {};
}

Result<void> DatasetWriter::endSequence() {
    VKFACE_CHECK(open_);
    sequences_.push_back(std::move(*open_));
    open_.reset();
    return {};
}

Result<void> DatasetWriter::writeDescription(bool complete, const std::string& reason) {
    nlohmann::json cameras = nlohmann::json::object();
    for (Camera c : kCameras) {
        if (!has(c)) {
            continue;
        }
        const StoredLayout l = storedLayout(c);
        cameras[cameraName(c)] = {
            {"width", l.width},
            {"height", l.height},
            {"channels", storedChannels(c)},
            {"fps", cameraFps(c)},
            {"field", {{"x", l.fieldX}, {"y", l.fieldY}, {"width", l.fieldWidth}, {"height", l.fieldHeight}}},
            {"frames", frames(c)},
        };
        if (c == Camera::Eye && gazeWritten_) {
            cameras[cameraName(c)]["gaze"] = "gaze.csv";
        }
    }
    nlohmann::json sequences = nlohmann::json::array();
    nlohmann::json identities = nlohmann::json::array();
    for (const Sequence& s : sequences_) {
        sequences.push_back(sequenceJson(s));
        const nlohmann::json identity{{"seed", s.identity}, {"heldOut", s.split == Split::HeldOut}};
        if (std::find(identities.begin(), identities.end(), identity) == identities.end()) {
            identities.push_back(identity);
        }
    }
    nlohmann::json d{{"generator", kDatasetGenerator}, {"complete", complete}, {"status", reason},
                     {"made", options_.description},   {"cameras", cameras},   {"identities", identities},
                     {"sequences", sequences}};
    return replaceFile(folder_ / "dataset.json", d.dump(2) + "\n");
}

Result<void> DatasetWriter::finish() {
    VKFACE_CHECK(!open_ && !finished_);
    if (failure_) {
        return makeError(*failure_);
    }
    if (std::optional<std::string> error = encoder_->drain()) {
        return fail(Error{*error});
    }
    for (Camera c : kCameras) {
        if (!has(c)) {
            continue;
        }
        const fs::path dir = folder_ / cameraName(c);
        if (Result<void> r = rig::writeLabels(dir / "labels.csv", labels_[slot(c)]); !r) {
            return fail(std::move(r).error());
        }
        std::string index = "frame,bytes\n";
        const std::vector<std::uint64_t>& sizes = encoder_->sizes(c);
        VKFACE_CHECK(sizes.size() == frames(c));
        for (std::size_t i = 0; i < sizes.size(); ++i) {
            index += fmt::format("{},{}\n", i, sizes[i]);
        }
        if (Result<void> r = replaceFile(dir / "index.csv", index); !r) {
            return fail(std::move(r).error());
        }
        if (c == Camera::Eye && gazeKnown_ && frames(c) > 0) {
            if (Result<void> r = replaceFile(dir / "gaze.csv", std::string(kGazeHeader) + "\n" + gazeRows_); !r) {
                return fail(std::move(r).error());
            }
            gazeWritten_ = true;
        }
    }
    // Every frame on the disk before the description says so.
    const int fd = ::open(folder_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0 || ::syncfs(fd) != 0) {
        const int error = errno;
        if (fd >= 0) {
            ::close(fd);
        }
        return fail(Error{ioFailure(folder_, "flushing", error)});
    }
    ::close(fd);
    if (Result<void> r = writeDescription(true, "complete"); !r) {
        return fail(std::move(r).error());
    }
    finished_ = true;
    return {};
}

Result<void> writeTake(DatasetWriter& writer, SyntheticHeadset& headset, const Take& take,
                       const std::function<void(std::uint64_t)>& progress) {
    if (!(take.duration > 0) || !take.at) {
        return makeError("a take needs a duration and its performance");
    }
    Sequence sequence;
    sequence.identity = take.identitySeed;
    sequence.split = take.split;
    sequence.session = take.session;
    sequence.about = take.about;
    VKFACE_TRY(writer.beginSequence(std::move(sequence)));
    const std::uint64_t mouthFrames = writer.has(Camera::Mouth) ? framesOver(Camera::Mouth, take.duration) : 0;
    const std::uint64_t eyeFrames = writer.has(Camera::Eye) ? framesOver(Camera::Eye, take.duration) : 0;
    std::uint64_t m = 0, e = 0, done = 0;
    // Both cameras in time order (the mouth first where they coincide).
    while (m < mouthFrames || e < eyeFrames) {
        const double tm = static_cast<double>(m) / kMouthFps;
        const double te = static_cast<double>(e) / kEyeFps;
        const bool mouth = m < mouthFrames && (e >= eyeFrames || tm <= te);
        const Camera camera = mouth ? Camera::Mouth : Camera::Eye;
        const double t = mouth ? tm : te;
        std::uint64_t& index = mouth ? m : e;
        Moment moment = take.at(t);
        moment.progress = t / take.duration;
        VKFACE_ASSIGN(renderer::Image image, headset.frame(camera, moment, index));
        VKFACE_TRY(writer.addFrame(camera, t, std::move(image), moment.weights, moment.neutral, moment.gaze));
        ++index;
        if (progress) {
            progress(++done);
        }
    }
    return writer.endSequence();
}

} // namespace vkface::synth
