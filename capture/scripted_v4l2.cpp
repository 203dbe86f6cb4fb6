#include "capture/scripted_v4l2.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <linux/videodev2.h>
#include <sys/mman.h>

namespace vkface::capture {

namespace {

constexpr std::uint32_t kMaxBuffers = 8;
constexpr off_t kOffsetStep = 1 << 20;

std::uint32_t bytesPerPixelOf(std::uint32_t fourcc) {
    switch (fourcc) {
    case V4L2_PIX_FMT_GREY:
        return 1;
    case V4L2_PIX_FMT_YUYV:
    case V4L2_PIX_FMT_UYVY:
        return 2;
    default:
        return 3;
    }
}

void copyName(__u8* out, std::size_t size, const std::string& text) {
    std::memset(out, 0, size);
    std::memcpy(out, text.data(), std::min(size - 1, text.size()));
}

v4l2_fract intervalOf(double fps) {
    const double rounded = std::round(fps);
    if (std::abs(fps - rounded) < 1e-9) {
        return {1, static_cast<std::uint32_t>(rounded)};
    }
    return {1000, static_cast<std::uint32_t>(std::lround(fps * 1000))};
}

} // namespace

struct ScriptedV4l2::Device {
    ScriptedCamera spec;
    bool present = true;
    std::uint64_t produced = 0;
};

struct ScriptedV4l2::Handle {
    Device* device = nullptr;
    bool lost = false;
    v4l2_pix_format format{};
    double fps = 0;
    std::vector<std::shared_ptr<std::vector<std::uint8_t>>> buffers;
    std::vector<bool> queuedFlags;
    std::deque<std::uint32_t> queue;
    bool streaming = false;
    bool reading = false; // read() has started capture
    std::uint32_t sequence = 0;
    std::int64_t startNs = 0;
    std::uint64_t delivered = 0; // frames produced on this handle, for pacing
};

struct ScriptedV4l2::Produced {
    std::vector<std::uint8_t> bytes;
    std::uint32_t sequence = 0;
    std::uint32_t flags = 0;
    std::int64_t timeNs = 0;
};

ScriptedV4l2::ScriptedV4l2() = default;
ScriptedV4l2::~ScriptedV4l2() = default;

void ScriptedV4l2::add(ScriptedCamera camera) {
    std::lock_guard lock(mutex_);
    auto device = std::make_unique<Device>();
    device->spec = std::move(camera);
    devices_.push_back(std::move(device));
}

ScriptedV4l2::Device* ScriptedV4l2::findDevice(const std::string& path) {
    for (auto& d : devices_) {
        if (d->spec.path == path) {
            return d.get();
        }
    }
    return nullptr;
}

ScriptedV4l2::Handle* ScriptedV4l2::findHandle(int fd) {
    auto it = handles_.find(fd);
    return it == handles_.end() ? nullptr : it->second.get();
}

void ScriptedV4l2::markLost(Device& device) {
    device.present = false;
    for (auto& [fd, h] : handles_) {
        if (h->device == &device) {
            h->lost = true;
        }
    }
}

void ScriptedV4l2::unplug(const std::string& path) {
    std::lock_guard lock(mutex_);
    Device* d = findDevice(path);
    VKFACE_CHECK_MSG(d != nullptr, "unplug: no scripted camera at that path");
    markLost(*d);
}

void ScriptedV4l2::replug(const std::string& path, const std::string& newPath) {
    std::lock_guard lock(mutex_);
    Device* d = findDevice(path);
    VKFACE_CHECK_MSG(d != nullptr, "replug: no scripted camera at that path");
    d->present = true;
    if (!newPath.empty()) {
        d->spec.path = newPath;
    }
}

void ScriptedV4l2::setOpenErrno(const std::string& path, int error) {
    std::lock_guard lock(mutex_);
    Device* d = findDevice(path);
    VKFACE_CHECK_MSG(d != nullptr, "setOpenErrno: no scripted camera at that path");
    d->spec.openErrno = error;
}

int ScriptedV4l2::openFds() const {
    std::lock_guard lock(mutex_);
    return static_cast<int>(handles_.size());
}

int ScriptedV4l2::liveMappings() const {
    std::lock_guard lock(mutex_);
    return static_cast<int>(mappings_.size());
}

int ScriptedV4l2::open(const char* path, int) {
    std::lock_guard lock(mutex_);
    Device* d = findDevice(path);
    if (d == nullptr || !d->present) {
        errno = ENOENT;
        return -1;
    }
    if (d->spec.openErrno != 0) {
        errno = d->spec.openErrno;
        return -1;
    }
    auto h = std::make_unique<Handle>();
    h->device = d;
    const ScriptedFormat& f = d->spec.formats.at(0);
    h->format.pixelformat = f.fourcc;
    h->format.width = f.sizes.at(0).width;
    h->format.height = f.sizes.at(0).height;
    h->fps = f.sizes.at(0).fps.empty() ? 0 : f.sizes.at(0).fps.front();
    const int fd = nextFd_++;
    handles_[fd] = std::move(h);
    return fd;
}

int ScriptedV4l2::close(int fd) {
    std::lock_guard lock(mutex_);
    if (handles_.erase(fd) == 0) {
        errno = EBADF;
        return -1;
    }
    return 0;
}

std::int64_t ScriptedV4l2::dueNs(const Handle& h) const {
    if (!h.device->spec.paced || h.fps <= 0) {
        return 0;
    }
    return h.startNs + static_cast<std::int64_t>(static_cast<double>(h.delivered + 1) * kNsPerSecond / h.fps);
}

std::optional<ScriptedV4l2::Produced> ScriptedV4l2::produce(Handle& h) {
    Device& d = *h.device;
    for (;;) {
        const std::uint64_t index = d.produced;
        auto fault = d.spec.faults.find(index);
        if (fault != d.spec.faults.end() && fault->second == ScriptedFault::Unplug) {
            d.spec.faults.erase(fault); // the camera comes back healthy when replugged
            markLost(d);
            return std::nullopt;
        }
        ++d.produced;
        const std::int64_t due = dueNs(h);
        ++h.delivered;
        Produced p;
        p.sequence = h.sequence++;
        p.timeNs = due != 0 ? due : monotonicNs();
        if (fault != d.spec.faults.end() && fault->second == ScriptedFault::Lost) {
            continue;
        }
        p.bytes = d.spec.payload(index, h.format.pixelformat, h.format.width, h.format.height);
        if (fault != d.spec.faults.end()) {
            switch (fault->second) {
            case ScriptedFault::Empty:
                p.bytes.clear();
                break;
            case ScriptedFault::Flagged:
                p.flags |= V4L2_BUF_FLAG_ERROR;
                break;
            case ScriptedFault::Garbage:
                std::fill(p.bytes.begin(), p.bytes.end(), std::uint8_t{0});
                p.bytes.resize(std::min<std::size_t>(p.bytes.size(), 64));
                break;
            default:
                break;
            }
        }
        return p;
    }
}

int ScriptedV4l2::ioctl(int fd, unsigned long request, void* argument) {
    std::lock_guard lock(mutex_);
    Handle* h = findHandle(fd);
    if (h == nullptr) {
        errno = EBADF;
        return -1;
    }
    if (h->lost) {
        errno = ENODEV;
        return -1;
    }
    return ioctlLocked(*h, request, argument);
}

int ScriptedV4l2::ioctlLocked(Handle& h, unsigned long request, void* argument) {
    const ScriptedCamera& spec = h.device->spec;
    auto fail = [](int error) {
        errno = error;
        return -1;
    };
    auto findFormat = [&](std::uint32_t fourcc) -> const ScriptedFormat* {
        for (const ScriptedFormat& f : spec.formats) {
            if (f.fourcc == fourcc) {
                return &f;
            }
        }
        return nullptr;
    };
    auto findSize = [&](const ScriptedFormat& f, std::uint32_t w, std::uint32_t hgt) -> const ScriptedFrameSize* {
        for (const ScriptedFrameSize& s : f.sizes) {
            if (s.width == w && s.height == hgt) {
                return &s;
            }
        }
        return nullptr;
    };
    switch (request) {
    case VIDIOC_QUERYCAP: {
        auto* cap = static_cast<v4l2_capability*>(argument);
        *cap = {};
        copyName(cap->driver, sizeof(cap->driver), spec.driver);
        copyName(cap->card, sizeof(cap->card), spec.card);
        copyName(cap->bus_info, sizeof(cap->bus_info), spec.busInfo);
        cap->device_caps = (spec.metadataOnly ? V4L2_CAP_META_CAPTURE : V4L2_CAP_VIDEO_CAPTURE) |
                           (spec.streaming ? V4L2_CAP_STREAMING : 0) | (spec.readWrite ? V4L2_CAP_READWRITE : 0);
        cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
    }
    case VIDIOC_ENUM_FMT: {
        auto* desc = static_cast<v4l2_fmtdesc*>(argument);
        if (desc->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || desc->index >= spec.formats.size()) {
            return fail(EINVAL);
        }
        const ScriptedFormat& f = spec.formats[desc->index];
        desc->pixelformat = f.fourcc;
        desc->flags = f.compressed ? V4L2_FMT_FLAG_COMPRESSED : 0;
        copyName(desc->description, sizeof(desc->description), f.description);
        return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
        auto* e = static_cast<v4l2_frmsizeenum*>(argument);
        const ScriptedFormat* f = findFormat(e->pixel_format);
        if (f == nullptr || e->index >= f->sizes.size()) {
            return fail(EINVAL);
        }
        e->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        e->discrete = {f->sizes[e->index].width, f->sizes[e->index].height};
        return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* e = static_cast<v4l2_frmivalenum*>(argument);
        const ScriptedFormat* f = findFormat(e->pixel_format);
        const ScriptedFrameSize* s = f ? findSize(*f, e->width, e->height) : nullptr;
        if (s == nullptr || e->index >= s->fps.size()) {
            return fail(EINVAL);
        }
        e->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        e->discrete = intervalOf(s->fps[e->index]);
        return 0;
    }
    case VIDIOC_G_FMT: {
        auto* f = static_cast<v4l2_format*>(argument);
        if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
            return fail(EINVAL);
        }
        f->fmt.pix = h.format;
        return 0;
    }
    case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(argument);
        if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
            return fail(EINVAL);
        }
        if (!h.buffers.empty() || h.streaming || h.reading) {
            return fail(EBUSY);
        }
        // As drivers do: an unknown format becomes the first one, an unknown size the nearest offered.
        const ScriptedFormat* format = findFormat(f->fmt.pix.pixelformat);
        format = format ? format : &spec.formats.at(0);
        const ScriptedFrameSize* best = &format->sizes.at(0);
        auto distance = [&](const ScriptedFrameSize& s) {
            return std::abs(static_cast<double>(s.width) - f->fmt.pix.width) +
                   std::abs(static_cast<double>(s.height) - f->fmt.pix.height);
        };
        for (const ScriptedFrameSize& s : format->sizes) {
            best = distance(s) < distance(*best) ? &s : best;
        }
        v4l2_pix_format pix{};
        pix.pixelformat = format->fourcc;
        pix.width = best->width;
        pix.height = best->height;
        pix.field = V4L2_FIELD_NONE;
        pix.bytesperline = format->compressed ? 0 : best->width * bytesPerPixelOf(format->fourcc);
        pix.sizeimage = format->compressed ? best->width * best->height * 2 : pix.bytesperline * best->height;
        pix.colorspace = V4L2_COLORSPACE_SRGB;
        h.format = pix;
        h.fps = best->fps.empty() ? 0 : best->fps.front();
        f->fmt.pix = pix;
        return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(argument);
        if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
            return fail(EINVAL);
        }
        const ScriptedFormat* f = findFormat(h.format.pixelformat);
        const ScriptedFrameSize* s = f ? findSize(*f, h.format.width, h.format.height) : nullptr;
        if (request == VIDIOC_S_PARM && s != nullptr && !s->fps.empty()) {
            const v4l2_fract& t = p->parm.capture.timeperframe;
            const double wanted = t.numerator == 0 ? s->fps.front() : static_cast<double>(t.denominator) / t.numerator;
            double nearest = s->fps.front();
            for (double fps : s->fps) {
                nearest = std::abs(fps - wanted) < std::abs(nearest - wanted) ? fps : nearest;
            }
            h.fps = nearest;
        }
        p->parm.capture = {};
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe = h.fps > 0 ? intervalOf(h.fps) : v4l2_fract{0, 0};
        return 0;
    }
    case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(argument);
        if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP || !spec.streaming ||
            spec.reqbufsEinval) {
            return fail(EINVAL);
        }
        if (h.streaming || h.reading) {
            return fail(EBUSY);
        }
        for (const auto& b : h.buffers) {
            if (b.use_count() > 1) {
                return fail(EBUSY); // still mapped
            }
        }
        h.buffers.clear();
        h.queue.clear();
        h.queuedFlags.clear();
        r->count = std::min(r->count, kMaxBuffers);
        for (std::uint32_t i = 0; i < r->count; ++i) {
            h.buffers.push_back(std::make_shared<std::vector<std::uint8_t>>(h.format.sizeimage));
            h.queuedFlags.push_back(false);
        }
        return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP || b->index >= h.buffers.size()) {
            return fail(EINVAL);
        }
        if (request == VIDIOC_QUERYBUF) {
            b->length = static_cast<std::uint32_t>(h.buffers[b->index]->size());
            b->m.offset = static_cast<std::uint32_t>(b->index * kOffsetStep);
            b->flags = h.queuedFlags[b->index] ? V4L2_BUF_FLAG_QUEUED : 0;
            return 0;
        }
        if (h.queuedFlags[b->index]) {
            return fail(EINVAL);
        }
        h.queuedFlags[b->index] = true;
        h.queue.push_back(b->index);
        return 0;
    }
    case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (!h.streaming) {
            return fail(EINVAL);
        }
        if (h.queue.empty() || (dueNs(h) != 0 && monotonicNs() < dueNs(h))) {
            return fail(EAGAIN);
        }
        std::optional<Produced> p = produce(h);
        if (!p) {
            return fail(ENODEV);
        }
        const std::uint32_t index = h.queue.front();
        h.queue.pop_front();
        h.queuedFlags[index] = false;
        std::vector<std::uint8_t>& storage = *h.buffers[index];
        const std::size_t used = std::min(storage.size(), p->bytes.size());
        std::copy_n(p->bytes.begin(), used, storage.begin());
        *b = {};
        b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b->memory = V4L2_MEMORY_MMAP;
        b->index = index;
        b->bytesused = static_cast<std::uint32_t>(used);
        b->length = static_cast<std::uint32_t>(storage.size());
        b->sequence = p->sequence;
        b->field = V4L2_FIELD_NONE;
        b->flags = p->flags | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        b->timestamp.tv_sec = p->timeNs / kNsPerSecond;
        b->timestamp.tv_usec = (p->timeNs % kNsPerSecond) / 1000;
        return 0;
    }
    case VIDIOC_STREAMON:
        if (h.buffers.empty()) {
            return fail(EINVAL);
        }
        if (spec.streamonErrno != 0) {
            return fail(spec.streamonErrno);
        }
        h.streaming = true;
        h.startNs = monotonicNs();
        h.delivered = 0;
        return 0;
    case VIDIOC_STREAMOFF:
        h.streaming = false;
        h.queue.clear();
        std::fill(h.queuedFlags.begin(), h.queuedFlags.end(), false);
        return 0;
    default:
        return fail(ENOTTY);
    }
}

void* ScriptedV4l2::mmap(std::size_t length, int, int, int fd, off_t offset) {
    std::lock_guard lock(mutex_);
    Handle* h = findHandle(fd);
    const std::size_t index = static_cast<std::size_t>(offset / kOffsetStep);
    if (h == nullptr || h->lost || h->device->spec.mmapFails || offset % kOffsetStep != 0 ||
        index >= h->buffers.size() || length != h->buffers[index]->size()) {
        errno = h != nullptr && h->lost ? ENODEV : EINVAL;
        return MAP_FAILED;
    }
    void* address = h->buffers[index]->data();
    if (mappings_.count(address) != 0) {
        errno = EINVAL; // the camera code maps each buffer once
        return MAP_FAILED;
    }
    mappings_[address] = h->buffers[index];
    return address;
}

int ScriptedV4l2::munmap(void* address, std::size_t length) {
    std::lock_guard lock(mutex_);
    auto it = mappings_.find(address);
    if (it == mappings_.end() || it->second->size() != length) {
        errno = EINVAL;
        return -1;
    }
    mappings_.erase(it);
    return 0;
}

ssize_t ScriptedV4l2::read(int fd, void* buffer, std::size_t bytes) {
    std::lock_guard lock(mutex_);
    Handle* h = findHandle(fd);
    if (h == nullptr) {
        errno = EBADF;
        return -1;
    }
    if (h->lost) {
        errno = ENODEV;
        return -1;
    }
    if (!h->device->spec.readWrite) {
        errno = EINVAL;
        return -1;
    }
    if (h->streaming || !h->buffers.empty()) {
        errno = EBUSY;
        return -1;
    }
    if (!h->reading) {
        h->reading = true;
        h->startNs = monotonicNs();
    }
    if (dueNs(*h) != 0 && monotonicNs() < dueNs(*h)) {
        errno = EAGAIN;
        return -1;
    }
    std::optional<Produced> p = produce(*h);
    if (!p) {
        errno = ENODEV;
        return -1;
    }
    const std::size_t n = std::min(bytes, p->bytes.size());
    std::memcpy(buffer, p->bytes.data(), n);
    return static_cast<ssize_t>(n);
}

int ScriptedV4l2::poll(pollfd* fds, nfds_t count, int timeoutMs) {
    VKFACE_CHECK(count == 1);
    const std::int64_t deadline = monotonicNs() + static_cast<std::int64_t>(std::max(timeoutMs, 0)) * kNsPerMs;
    for (;;) {
        std::int64_t wakeNs = deadline;
        {
            std::lock_guard lock(mutex_);
            Handle* h = findHandle(fds[0].fd);
            fds[0].revents = 0;
            if (h == nullptr) {
                fds[0].revents = POLLNVAL;
                return 1;
            }
            if (h->lost) {
                fds[0].revents = POLLERR | POLLHUP;
                return 1;
            }
            const bool readable = h->streaming ? !h->queue.empty() : h->device->spec.readWrite;
            if (!h->streaming && !h->device->spec.readWrite) {
                fds[0].revents = POLLERR;
                return 1;
            }
            if (readable) {
                if (!h->reading && !h->streaming) {
                    h->reading = true;
                    h->startNs = monotonicNs();
                }
                const std::int64_t due = dueNs(*h);
                if (due == 0 || monotonicNs() >= due) {
                    fds[0].revents = POLLIN;
                    return 1;
                }
                wakeNs = std::min(wakeNs, due);
            }
        }
        if (monotonicNs() >= deadline) {
            return 0;
        }
        // Sleep in short steps so an unplug from another thread is seen promptly.
        sleepUntilNs(std::min(wakeNs, monotonicNs() + 5 * kNsPerMs));
    }
}

std::vector<std::string> ScriptedV4l2::listDevices() {
    std::lock_guard lock(mutex_);
    std::vector<std::string> paths;
    for (const auto& d : devices_) {
        if (d->present) {
            paths.push_back(d->spec.path);
        }
    }
    std::sort(paths.begin(), paths.end());
    return paths;
}

} // namespace vkface::capture
