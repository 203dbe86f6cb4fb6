#include "core/files.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <unistd.h>

namespace vkface {
namespace {

std::string describeErrno(int error) {
    std::string text = std::strerror(error);
    if (error == ENOSPC || error == EDQUOT) {
        text += " (the disk is full)";
    }
    return text;
}

Error failure(std::string what, const std::filesystem::path& file, int error) {
    return makeError(what + " " + file.string() + " failed: " + describeErrno(error));
}

// Flushes the file or folder at `path` to the disk.
int syncPath(const std::filesystem::path& path, int flags) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    if (fd < 0) {
        return errno;
    }
    const int error = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    return error;
}

// Writes all of `bytes` to the new file `temp` and flushes it to the disk. Removes `temp` on failure.
Result<void> writeNewFile(const std::filesystem::path& temp, std::span<const std::byte> bytes) {
    ::unlink(temp.c_str()); // a leftover of an earlier process with the same id
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
        const int error = errno;
        std::string message = "cannot create " + temp.string() + ": " + describeErrno(error);
        if (error == ENOENT) {
            message += " (is the folder " + temp.parent_path().string() + " there?)";
        }
        return makeError(message);
    }
    auto fail = [&](const char* what, int error) -> Result<void> {
        ::close(fd);
        ::unlink(temp.c_str());
        return failure(what, temp, error);
    };
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return fail("writing", n < 0 ? errno : EIO);
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) {
        return fail("flushing", errno);
    }
    if (::close(fd) != 0) {
        const int error = errno;
        ::unlink(temp.c_str());
        return failure("closing", temp, error);
    }
    return {};
}

// Renames the complete file `temp` over `path` and flushes the folder, so that the rename survives a crash.
Result<void> moveOver(const std::filesystem::path& temp, const std::filesystem::path& path) {
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        const int error = errno;
        ::unlink(temp.c_str());
        return makeError("renaming " + temp.string() + " to " + path.string() + " failed: " + describeErrno(error));
    }
    const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
    if (const int error = syncPath(folder, O_RDONLY | O_DIRECTORY); error != 0) {
        return makeError(path.string() +
                         " was written, but flushing its folder to the disk failed: " + describeErrno(error));
    }
    return {};
}

Result<void> checkTarget(const std::filesystem::path& path) {
    if (path.filename().empty()) {
        return makeError(path.string() + " names a folder, not a file");
    }
    return {};
}

} // namespace

std::filesystem::path temporaryFileFor(const std::filesystem::path& path) {
    std::filesystem::path temp = path;
    temp.replace_filename("." + path.stem().string() + "." + std::to_string(::getpid()) + ".tmp" +
                          path.extension().string());
    return temp;
}

Result<void> replaceFile(const std::filesystem::path& path, std::span<const std::byte> bytes) {
    if (Result<void> target = checkTarget(path); !target) {
        return target;
    }
    const std::filesystem::path temp = temporaryFileFor(path);
    if (Result<void> written = writeNewFile(temp, bytes); !written) {
        return written;
    }
    return moveOver(temp, path);
}

Result<void> replaceFile(const std::filesystem::path& path, std::string_view text) {
    return replaceFile(path, std::as_bytes(std::span(text.data(), text.size())));
}

Result<void> replaceFileWith(const std::filesystem::path& path,
                             const std::function<Result<void>(const std::filesystem::path&)>& write) {
    if (Result<void> target = checkTarget(path); !target) {
        return target;
    }
    const std::filesystem::path temp = temporaryFileFor(path);
    ::unlink(temp.c_str());
    if (Result<void> written = write(temp); !written) {
        ::unlink(temp.c_str());
        return written;
    }
    if (const int error = syncPath(temp, O_RDONLY); error != 0) {
        ::unlink(temp.c_str());
        return error == ENOENT ? makeError("the writer of " + path.string() + " made no file")
                               : failure("flushing", temp, error);
    }
    return moveOver(temp, path);
}

} // namespace vkface
