#include "capture/record_file.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>
#include <zlib.h>

namespace vkface::capture {

static_assert(std::endian::native == std::endian::little, "recordings are little-endian, as is the host");

namespace {

constexpr char kMagic[8] = {'V', 'K', 'F', 'R', 'E', 'C', '\r', '\n'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kRecordMagic = 0x44524b56; // "VKRD"
constexpr std::size_t kFileHeaderBytes = 20;
constexpr std::size_t kRecordHeaderBytes = 24;
constexpr std::uint32_t kMaxPayloadBytes = 256u << 20;
constexpr std::uint64_t kMaxZeroTail = 1u << 20; // a power cut zero-fills at most a few pages

struct RecordHeader {
    std::uint32_t magic;
    std::uint32_t type;
    std::uint32_t payloadBytes;
    std::uint32_t crc;
    std::int64_t timeNs;
};
static_assert(sizeof(RecordHeader) == kRecordHeaderBytes);

std::uint32_t crcOf(std::uint32_t crc, const void* data, std::size_t size) {
    const auto* bytes = static_cast<const Bytef*>(data);
    while (size > 0) {
        const auto chunk = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
        crc = static_cast<std::uint32_t>(crc32(crc, bytes, chunk));
        bytes += chunk;
        size -= chunk;
    }
    return crc;
}

std::uint32_t recordCrc(const RecordHeader& h, std::span<const std::span<const std::uint8_t>> parts) {
    std::uint32_t crc = crcOf(0, &h.type, 8);
    crc = crcOf(crc, &h.timeNs, 8);
    for (std::span<const std::uint8_t> p : parts) {
        crc = crcOf(crc, p.data(), p.size());
    }
    return crc;
}

class SystemFileIo final : public FileIo {
public:
    ssize_t writev(int fd, const iovec* parts, int count) override { return ::writev(fd, parts, count); }
    int fdatasync(int fd) override { return ::fdatasync(fd); }
    int ftruncate(int fd, off_t length) override { return ::ftruncate(fd, length); }
};

// Writes all of `parts`, continuing after short writes. Returns 0 or the errno that stopped it.
int writeAll(FileIo& io, int fd, std::vector<iovec> parts) {
    std::size_t first = 0;
    while (first < parts.size()) {
        const int count = static_cast<int>(std::min<std::size_t>(parts.size() - first, IOV_MAX));
        const ssize_t n = io.writev(fd, parts.data() + first, count);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            return errno;
        }
        if (n == 0) {
            return EIO;
        }
        auto left = static_cast<std::size_t>(n);
        while (first < parts.size() && left >= parts[first].iov_len) {
            left -= parts[first].iov_len;
            ++first;
        }
        if (left > 0) {
            parts[first].iov_base = static_cast<char*>(parts[first].iov_base) + left;
            parts[first].iov_len -= left;
        }
        while (first < parts.size() && parts[first].iov_len == 0) {
            ++first;
        }
    }
    return 0;
}

} // namespace

FileIo& systemFileIo() {
    static SystemFileIo io;
    return io;
}

Result<RecordWriter> RecordWriter::create(const std::filesystem::path& path, const nlohmann::json& header, FileIo& io,
                                          RecordWriterOptions options) {
    RecordWriter writer;
    writer.path_ = path;
    writer.io_ = &io;
    writer.options_ = options;
    writer.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (writer.fd_ < 0) {
        return makeError(fmt::format("cannot create {}: {}", path.string(), std::strerror(errno)));
    }
    const std::string json = header.dump();
    std::array<std::uint32_t, 3> fields{kVersion, static_cast<std::uint32_t>(json.size()),
                                        crcOf(0, json.data(), json.size())};
    std::vector<iovec> parts{{const_cast<char*>(kMagic), sizeof(kMagic)},
                             {fields.data(), sizeof(fields)},
                             {const_cast<char*>(json.data()), json.size()}};
    if (const int error = writeAll(io, writer.fd_, parts); error != 0) {
        return writer.failWrite(error);
    }
    writer.size_ = kFileHeaderBytes + json.size();
    writer.lastSyncNs_ = monotonicNs();
    return writer;
}

RecordWriter::RecordWriter(RecordWriter&& other) noexcept
    : path_(std::move(other.path_))
    , io_(other.io_)
    , options_(other.options_)
    , fd_(std::exchange(other.fd_, -1))
    , size_(other.size_)
    , records_(other.records_)
    , syncedSize_(other.syncedSize_)
    , syncedRecords_(other.syncedRecords_)
    , lastSyncNs_(other.lastSyncNs_)
    , failure_(std::move(other.failure_)) {}

RecordWriter& RecordWriter::operator=(RecordWriter&& other) noexcept {
    if (this != &other) {
        if (fd_ >= 0) {
            ::close(fd_);
        }
        path_ = std::move(other.path_);
        io_ = other.io_;
        options_ = other.options_;
        fd_ = std::exchange(other.fd_, -1);
        size_ = other.size_;
        records_ = other.records_;
        syncedSize_ = other.syncedSize_;
        syncedRecords_ = other.syncedRecords_;
        lastSyncNs_ = other.lastSyncNs_;
        failure_ = std::move(other.failure_);
    }
    return *this;
}

RecordWriter::~RecordWriter() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

Error RecordWriter::failWrite(int error) {
    // Cut the file back to its last whole record so it stays readable.
    if (fd_ >= 0) {
        io_->ftruncate(fd_, static_cast<off_t>(size_));
    }
    std::string reason;
    switch (error) {
    case ENOSPC:
        reason = "the disk is full";
        break;
    case EDQUOT:
        reason = "the disk quota is used up";
        break;
    case EFBIG:
        reason = "the file reached the size limit (ulimit -f, or the file system's)";
        break;
    default:
        reason = std::strerror(error);
    }
    failure_ = makeError(fmt::format("writing {} failed: {}; the recording stopped, keeping its {} whole records "
                                     "({:.1f} MB); free some space before recording again",
                                     path_.string(), reason, records_, static_cast<double>(size_) / 1e6));
    return *failure_;
}

Result<void> RecordWriter::append(RecordType type, std::int64_t timeNs,
                                  std::span<const std::span<const std::uint8_t>> parts) {
    if (failure_) {
        return *failure_;
    }
    VKFACE_CHECK_MSG(fd_ >= 0, "append after close");
    std::size_t payloadBytes = 0;
    for (std::span<const std::uint8_t> p : parts) {
        payloadBytes += p.size();
    }
    VKFACE_CHECK_MSG(payloadBytes <= kMaxPayloadBytes, "record payload over 256 MiB");
    RecordHeader header{kRecordMagic, static_cast<std::uint32_t>(type), static_cast<std::uint32_t>(payloadBytes), 0,
                        timeNs};
    header.crc = recordCrc(header, parts);
    std::vector<iovec> iov;
    iov.reserve(parts.size() + 1);
    iov.push_back({&header, sizeof(header)});
    for (std::span<const std::uint8_t> p : parts) {
        if (!p.empty()) {
            iov.push_back({const_cast<std::uint8_t*>(p.data()), p.size()});
        }
    }
    if (const int error = writeAll(*io_, fd_, std::move(iov)); error != 0) {
        return failWrite(error);
    }
    size_ += kRecordHeaderBytes + payloadBytes;
    ++records_;
    const std::int64_t now = monotonicNs();
    if (now - lastSyncNs_ >= options_.syncIntervalNs) {
        lastSyncNs_ = now;
        if (io_->fdatasync(fd_) != 0) {
            // Data since the last good sync may not be on disk: keep only what is known to be.
            const int error = errno;
            size_ = syncedSize_;
            records_ = syncedRecords_;
            return failWrite(error);
        }
        syncedSize_ = size_;
        syncedRecords_ = records_;
    }
    return {};
}

Result<void> RecordWriter::append(RecordType type, std::int64_t timeNs, std::span<const std::uint8_t> payload) {
    const std::span<const std::uint8_t> parts[] = {payload};
    return append(type, timeNs, parts);
}

Result<void> RecordWriter::close() {
    if (fd_ >= 0) {
        if (!failure_ && io_->fdatasync(fd_) != 0) {
            const int error = errno;
            size_ = syncedSize_;
            records_ = syncedRecords_;
            failWrite(error);
        }
        ::close(fd_);
        fd_ = -1;
    }
    if (failure_) {
        return *failure_;
    }
    return {};
}

Result<RecordReader> RecordReader::open(const std::filesystem::path& path) {
    RecordReader reader;
    reader.path_ = path;
    reader.file_.reset(std::fopen(path.c_str(), "rb"));
    if (!reader.file_) {
        return makeError(fmt::format("cannot open {}: {}", path.string(), std::strerror(errno)));
    }
    struct stat st {};
    if (fstat(fileno(reader.file_.get()), &st) != 0) {
        return makeError(fmt::format("cannot read {}: {}", path.string(), std::strerror(errno)));
    }
    reader.size_ = static_cast<std::uint64_t>(st.st_size);
    auto truncated = [&] {
        return makeError(
            fmt::format("{} is truncated: it ends inside its header ({} bytes)", path.string(), reader.size_));
    };
    if (reader.size_ < kFileHeaderBytes) {
        return truncated();
    }
    char magic[8] = {};
    std::array<std::uint32_t, 3> fields{};
    if (std::fread(magic, 1, sizeof(magic), reader.file_.get()) != sizeof(magic) ||
        std::fread(fields.data(), sizeof(fields), 1, reader.file_.get()) != 1) {
        return makeError(fmt::format("cannot read {}: {}", path.string(), std::strerror(errno)));
    }
    if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
        return makeError(fmt::format("{} is not a vkface recording stream (bad magic)", path.string()));
    }
    if (fields[0] != kVersion) {
        return makeError(fmt::format("{} has stream format version {}; this vkface reads version {}", path.string(),
                                     fields[0], kVersion));
    }
    if (reader.size_ < kFileHeaderBytes + fields[1]) {
        return truncated();
    }
    std::string json(fields[1], '\0');
    if (std::fread(json.data(), 1, json.size(), reader.file_.get()) != json.size() ||
        crcOf(0, json.data(), json.size()) != fields[2]) {
        return makeError(fmt::format("{} has a damaged header (checksum mismatch)", path.string()));
    }
    reader.header_ = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
    if (reader.header_.is_discarded()) {
        return makeError(fmt::format("{} has a damaged header (not JSON)", path.string()));
    }
    reader.offset_ = kFileHeaderBytes + json.size();
    return reader;
}

Result<bool> RecordReader::torn(std::uint64_t offset, const char* what) {
    ended_ = true;
    tornTail_ = fmt::format("{} ends with {} at byte {} (the recording was cut off there); its {} whole records "
                            "before it are used",
                            path_.string(), what, offset, records_);
    return false;
}

Result<bool> RecordReader::next(Record& record) {
    if (ended_) {
        return false;
    }
    if (offset_ == size_) {
        ended_ = true;
        return false;
    }
    if (size_ - offset_ < kRecordHeaderBytes) {
        return torn(offset_, "an incomplete record header");
    }
    RecordHeader h{};
    if (std::fread(&h, sizeof(h), 1, file_.get()) != 1) {
        return makeError(fmt::format("reading {} failed: {}", path_.string(), std::strerror(errno)));
    }
    const std::uint64_t end = offset_ + kRecordHeaderBytes + h.payloadBytes;
    if (h.magic != kRecordMagic || h.payloadBytes > kMaxPayloadBytes) {
        // After a power cut the tail of a file can read as zeros; anything else is damage.
        std::vector<std::uint8_t> rest(std::min<std::uint64_t>(size_ - offset_ - kRecordHeaderBytes, kMaxZeroTail));
        const bool zeros =
            offset_ + kRecordHeaderBytes + rest.size() == size_ &&
            std::fread(rest.data(), 1, rest.size(), file_.get()) == rest.size() &&
            std::all_of(rest.begin(), rest.end(), [](std::uint8_t b) { return b == 0; }) &&
            std::all_of(reinterpret_cast<const std::uint8_t*>(&h), reinterpret_cast<const std::uint8_t*>(&h + 1),
                        [](std::uint8_t b) { return b == 0; });
        if (zeros) {
            return torn(offset_, "zero-filled bytes");
        }
        return makeError(fmt::format("{} is corrupt: record {} at byte {} has a bad frame marker; the file was "
                                     "damaged after it was written",
                                     path_.string(), records_, offset_));
    }
    if (end > size_) {
        return torn(offset_, "an incomplete record");
    }
    record.payload.resize(h.payloadBytes);
    if (h.payloadBytes > 0 && std::fread(record.payload.data(), 1, h.payloadBytes, file_.get()) != h.payloadBytes) {
        return makeError(fmt::format("reading {} failed: {}", path_.string(), std::strerror(errno)));
    }
    const std::span<const std::uint8_t> parts[] = {record.payload};
    if (recordCrc(h, parts) != h.crc) {
        if (end == size_) {
            return torn(offset_, "a record whose bytes did not all reach the disk");
        }
        return makeError(fmt::format("{} is corrupt: record {} at byte {} fails its checksum; the file was damaged "
                                     "after it was written",
                                     path_.string(), records_, offset_));
    }
    if (h.type != static_cast<std::uint32_t>(RecordType::Data) &&
        h.type != static_cast<std::uint32_t>(RecordType::Gap)) {
        return makeError(fmt::format("{}: record {} has unknown type {} (written by a newer vkface?)", path_.string(),
                                     records_, h.type));
    }
    record.type = static_cast<RecordType>(h.type);
    record.timeNs = h.timeNs;
    offset_ = end;
    ++records_;
    return true;
}

} // namespace vkface::capture
