#include "capture/v4l2_api.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <dirent.h>
#include <fcntl.h>
#include <libv4l2.h>
#include <string_view>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <utility>

namespace vkface::capture {

namespace {

std::vector<std::string> videoNodes() {
    std::vector<std::pair<int, std::string>> found;
    if (DIR* dir = ::opendir("/dev")) {
        while (const dirent* e = ::readdir(dir)) {
            std::string_view name = e->d_name;
            constexpr std::string_view kPrefix = "video";
            if (!name.starts_with(kPrefix) || name.size() == kPrefix.size()) {
                continue;
            }
            int number = 0;
            const char* first = name.data() + kPrefix.size();
            const char* last = name.data() + name.size();
            auto [end, error] = std::from_chars(first, last, number);
            if (error == std::errc() && end == last) {
                found.emplace_back(number, "/dev/" + std::string(name));
            }
        }
        ::closedir(dir);
    }
    std::sort(found.begin(), found.end());
    std::vector<std::string> paths;
    for (auto& [number, path] : found) {
        paths.push_back(std::move(path));
    }
    return paths;
}

class KernelV4l2 final : public V4l2Api {
public:
    int open(const char* path, int flags) override { return ::open(path, flags | O_CLOEXEC); }
    int close(int fd) override { return ::close(fd); }
    int ioctl(int fd, unsigned long request, void* argument) override { return ::ioctl(fd, request, argument); }
    void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset) override {
        return ::mmap(nullptr, length, protection, flags, fd, offset);
    }
    int munmap(void* address, std::size_t length) override { return ::munmap(address, length); }
    ssize_t read(int fd, void* buffer, std::size_t bytes) override { return ::read(fd, buffer, bytes); }
    int poll(pollfd* fds, nfds_t count, int timeoutMs) override { return ::poll(fds, count, timeoutMs); }
    std::vector<std::string> listDevices() override { return videoNodes(); }
};

class LibV4l2 final : public V4l2Api {
public:
    int open(const char* path, int flags) override { return v4l2_open(path, flags | O_CLOEXEC); }
    int close(int fd) override { return v4l2_close(fd); }
    int ioctl(int fd, unsigned long request, void* argument) override { return v4l2_ioctl(fd, request, argument); }
    void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset) override {
        return v4l2_mmap(nullptr, length, protection, flags, fd, static_cast<int64_t>(offset));
    }
    int munmap(void* address, std::size_t length) override { return v4l2_munmap(address, length); }
    ssize_t read(int fd, void* buffer, std::size_t bytes) override { return v4l2_read(fd, buffer, bytes); }
    // libv4l2 has no poll wrapper: its fds are the kernel's.
    int poll(pollfd* fds, nfds_t count, int timeoutMs) override { return ::poll(fds, count, timeoutMs); }
    std::vector<std::string> listDevices() override { return videoNodes(); }
};

} // namespace

V4l2Api& kernelV4l2() {
    static KernelV4l2 api;
    return api;
}

V4l2Api& libV4l2() {
    static LibV4l2 api;
    return api;
}

int retryIoctl(V4l2Api& api, int fd, unsigned long request, void* argument) {
    int r = 0;
    do {
        r = api.ioctl(fd, request, argument);
    } while (r == -1 && errno == EINTR);
    return r;
}

V4l2Fd& V4l2Fd::operator=(V4l2Fd&& other) noexcept {
    if (this != &other) {
        reset();
        api_ = other.api_;
        fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
}

void V4l2Fd::reset() {
    if (fd_ >= 0) {
        api_->close(fd_);
        fd_ = -1;
    }
}

V4l2Mapping& V4l2Mapping::operator=(V4l2Mapping&& other) noexcept {
    if (this != &other) {
        reset();
        api_ = other.api_;
        address_ = std::exchange(other.address_, nullptr);
        length_ = other.length_;
    }
    return *this;
}

void V4l2Mapping::reset() {
    if (address_ != nullptr) {
        api_->munmap(address_, length_);
        address_ = nullptr;
    }
}

} // namespace vkface::capture
