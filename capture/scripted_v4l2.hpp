// Scripted V4L2 cameras: the V4l2Api of cameras that exist only in memory, for tests and for benchmarks on
// machines without cameras. The ioctls that the camera code uses follow the kernel's rules (EINVAL past the
// end of an enumeration, EBUSY for a format change while buffers exist or for freeing mapped buffers,
// ENODEV on every call after an unplug), so a misuse that a real driver would refuse fails here too.
//
// A script says what formats, sizes and rates a camera offers, what bytes each frame holds and what goes
// wrong at which frame: empty (0-byte) frames, frames the driver flags, frames lost inside the driver
// (holes in the sequence), undecodable frames, and unplugging. Thread-safe: a test thread may unplug and
// replug while a capture thread streams.
#pragma once

#include "capture/v4l2_api.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::capture {

struct ScriptedFrameSize {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::vector<double> fps; // discrete rates
};

struct ScriptedFormat {
    std::uint32_t fourcc = 0;
    std::string description;
    bool compressed = false;
    std::vector<ScriptedFrameSize> sizes;
};

enum class ScriptedFault {
    Empty,   // the frame arrives with 0 bytes used
    Flagged, // the frame arrives with V4L2_BUF_FLAG_ERROR
    Lost,    // the driver loses the frame: its sequence number is skipped
    Garbage, // the frame's bytes are not an image
    Unplug,  // the camera disappears instead of delivering this frame
};

struct ScriptedCamera {
    std::string path = "/dev/video0";
    std::string card = "Scripted Camera";
    std::string driver = "scripted";
    std::string busInfo = "usb-0000:00:14.0-1";
    bool metadataOnly = false;  // a UVC metadata node rather than a video capture device
    bool streaming = true;      // offers mmap streaming
    bool readWrite = false;     // offers read()
    bool reqbufsEinval = false; // VIDIOC_REQBUFS fails with EINVAL (no mmap support)
    bool mmapFails = false;     // mmap() fails with EINVAL
    int openErrno = 0;          // open() fails with this (EBUSY, EACCES) while nonzero
    int streamonErrno = 0;      // VIDIOC_STREAMON fails with this (ENOSPC: no USB bandwidth)
    bool paced = false;         // frames come at the negotiated rate; otherwise as fast as they are asked for
    std::vector<ScriptedFormat> formats;
    // The bytes of frame `index` (counting every frame the camera produces, across opens) in a format.
    std::function<std::vector<std::uint8_t>(std::uint64_t index, std::uint32_t fourcc, std::uint32_t width,
                                            std::uint32_t height)>
        payload;
    std::map<std::uint64_t, ScriptedFault> faults; // by frame index
};

class ScriptedV4l2 final : public V4l2Api {
public:
    ScriptedV4l2();
    ~ScriptedV4l2() override;

    void add(ScriptedCamera camera);
    // The camera vanishes: its node is gone and every open fd fails with ENODEV.
    void unplug(const std::string& path);
    // An unplugged camera returns, under `newPath` when given (a replug may get another /dev/videoN).
    void replug(const std::string& path, const std::string& newPath = {});
    void setOpenErrno(const std::string& path, int error);

    int openFds() const;
    int liveMappings() const;

    int open(const char* path, int flags) override;
    int close(int fd) override;
    int ioctl(int fd, unsigned long request, void* argument) override;
    void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset) override;
    int munmap(void* address, std::size_t length) override;
    ssize_t read(int fd, void* buffer, std::size_t bytes) override;
    int poll(pollfd* fds, nfds_t count, int timeoutMs) override;
    std::vector<std::string> listDevices() override;

private:
    struct Device;
    struct Handle;
    struct Produced;
    Device* findDevice(const std::string& path);
    void markLost(Device& device); // the node vanishes and its open fds fail with ENODEV
    Handle* findHandle(int fd);
    int ioctlLocked(Handle& h, unsigned long request, void* argument);
    std::optional<Produced> produce(Handle& h);
    std::int64_t dueNs(const Handle& h) const;

    mutable std::mutex mutex_;
    std::vector<std::unique_ptr<Device>> devices_;
    std::map<int, std::unique_ptr<Handle>> handles_;
    std::map<const void*, std::shared_ptr<std::vector<std::uint8_t>>> mappings_;
    int nextFd_ = 1000;
};

} // namespace vkface::capture
