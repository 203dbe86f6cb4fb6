// The system calls the V4L2 camera code makes, behind an interface so that tests drive it with a scripted
// device (scripted_v4l2.hpp). Every call behaves as the system call of the same name: failures return -1
// (MAP_FAILED for mmap) and set errno. Arguments are the real <linux/videodev2.h> structures.
//
// Two system backends: the kernel's calls, and libv4l2's v4l2_* wrappers, which additionally offer
// RGB24/BGR24 conversions of formats the camera code does not decode itself (Bayer, vendor formats).
#pragma once

#include "core/result.hpp"

#include <cstddef>
#include <cstdint>
#include <poll.h>
#include <string>
#include <sys/types.h>
#include <vector>

namespace vkface::capture {

class V4l2Api {
public:
    virtual ~V4l2Api() = default;
    virtual int open(const char* path, int flags) = 0;
    virtual int close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* argument) = 0;
    virtual void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset) = 0;
    virtual int munmap(void* address, std::size_t length) = 0;
    virtual ssize_t read(int fd, void* buffer, std::size_t bytes) = 0;
    virtual int poll(pollfd* fds, nfds_t count, int timeoutMs) = 0;
    // The video device nodes present now (/dev/video*), in numeric order.
    virtual std::vector<std::string> listDevices() = 0;
};

// Process-wide, stateless backends.
V4l2Api& kernelV4l2();
V4l2Api& libV4l2();

// ioctl, retried while it fails with EINTR.
int retryIoctl(V4l2Api& api, int fd, unsigned long request, void* argument);

// An open device node; closes it through the api that opened it.
class V4l2Fd {
public:
    V4l2Fd() = default;
    V4l2Fd(V4l2Api& api, int fd)
        : api_(&api)
        , fd_(fd) {}
    V4l2Fd(V4l2Fd&& other) noexcept
        : api_(other.api_)
        , fd_(other.fd_) {
        other.fd_ = -1;
    }
    V4l2Fd& operator=(V4l2Fd&& other) noexcept;
    V4l2Fd(const V4l2Fd&) = delete;
    V4l2Fd& operator=(const V4l2Fd&) = delete;
    ~V4l2Fd() { reset(); }

    int get() const { return fd_; }
    explicit operator bool() const { return fd_ >= 0; }
    void reset();

private:
    V4l2Api* api_ = nullptr;
    int fd_ = -1;
};

// One mmap'ed driver buffer; unmaps it through the api that mapped it.
class V4l2Mapping {
public:
    V4l2Mapping() = default;
    V4l2Mapping(V4l2Api& api, void* address, std::size_t length)
        : api_(&api)
        , address_(address)
        , length_(length) {}
    V4l2Mapping(V4l2Mapping&& other) noexcept
        : api_(other.api_)
        , address_(other.address_)
        , length_(other.length_) {
        other.address_ = nullptr;
    }
    V4l2Mapping& operator=(V4l2Mapping&& other) noexcept;
    V4l2Mapping(const V4l2Mapping&) = delete;
    V4l2Mapping& operator=(const V4l2Mapping&) = delete;
    ~V4l2Mapping() { reset(); }

    const std::uint8_t* data() const { return static_cast<const std::uint8_t*>(address_); }
    std::size_t size() const { return length_; }
    void reset();

private:
    V4l2Api* api_ = nullptr;
    void* address_ = nullptr;
    std::size_t length_ = 0;
};

} // namespace vkface::capture
