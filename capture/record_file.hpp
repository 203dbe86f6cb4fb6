// The append-only stream file of a recording: a header describing the stream, then records, each framed
// with its length and a CRC-32, so that a recording killed mid-write (SIGKILL, a crash) still reads back
// every record it completed.
//
// Layout, little-endian:
//   header   "VKFREC\r\n" (8 bytes), u32 version (1), u32 n, u32 crc32 of the n JSON bytes, the JSON
//   record   u32 'VKRD', u32 type, u32 payload bytes, u32 crc32 of (type, payload bytes, time, payload),
//            i64 time in ns, the payload
//
// Durability: each record is one writev(2), so a killed process leaves at most one record cut short, and
// what the kernel accepted survives the process. The writer calls fdatasync(2) at most once per
// syncInterval (default 1 s), so a power cut loses at most about that much. A write that fails (disk full,
// file size limit, I/O error) is cut back to the last whole record and the writer refuses further records:
// the file stays readable and keeps everything written before.
//
// Reading: a record cut off at the end of the file is a torn tail (the recording was interrupted): the
// reader stops before it and reports it as a warning. A damaged record followed by more data, or a bad
// header, is an error.
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <sys/types.h>
#include <sys/uio.h>
#include <vector>

namespace vkface::capture {

enum class RecordType : std::uint32_t {
    Data = 1,
    Gap = 2, // the source lost its device here; no payload
};

// The calls a writer makes on its file, so tests can fill the disk at a chosen byte.
class FileIo {
public:
    virtual ~FileIo() = default;
    virtual ssize_t writev(int fd, const iovec* parts, int count) = 0;
    virtual int fdatasync(int fd) = 0;
    virtual int ftruncate(int fd, off_t length) = 0;
};
FileIo& systemFileIo();

struct RecordWriterOptions {
    std::int64_t syncIntervalNs = 1'000'000'000;
};

class RecordWriter {
public:
    // Creates the file (it must not exist) and writes its header. `io` must outlive the writer.
    static Result<RecordWriter> create(const std::filesystem::path& path, const nlohmann::json& header,
                                       FileIo& io = systemFileIo(), RecordWriterOptions options = {});
    RecordWriter(RecordWriter&& other) noexcept;
    RecordWriter& operator=(RecordWriter&& other) noexcept;
    RecordWriter(const RecordWriter&) = delete;
    RecordWriter& operator=(const RecordWriter&) = delete;
    ~RecordWriter(); // closes without syncing; call close() to sync

    // Appends one record whose payload is the concatenation of `parts`.
    Result<void> append(RecordType type, std::int64_t timeNs, std::span<const std::span<const std::uint8_t>> parts);
    Result<void> append(RecordType type, std::int64_t timeNs, std::span<const std::uint8_t> payload);
    // Syncs and closes the file. Returns the error that stopped the writer, if one did.
    Result<void> close();

    std::uint64_t records() const { return records_; }
    std::uint64_t bytes() const { return size_; }
    const std::filesystem::path& path() const { return path_; }

private:
    RecordWriter() = default;
    Error failWrite(int error);

    std::filesystem::path path_;
    FileIo* io_ = nullptr;
    RecordWriterOptions options_;
    int fd_ = -1;
    std::uint64_t size_ = 0; // bytes of whole records (and the header) in the file
    std::uint64_t records_ = 0;
    std::uint64_t syncedSize_ = 0;
    std::uint64_t syncedRecords_ = 0;
    std::int64_t lastSyncNs_ = 0;
    std::optional<Error> failure_;
};

struct Record {
    RecordType type = RecordType::Data;
    std::int64_t timeNs = 0;
    std::vector<std::uint8_t> payload;
};

class RecordReader {
public:
    static Result<RecordReader> open(const std::filesystem::path& path);
    RecordReader(RecordReader&&) noexcept = default;
    RecordReader& operator=(RecordReader&&) noexcept = default;

    const nlohmann::json& header() const { return header_; }
    // Reads the next whole record into `record`: true, or false at the end (a torn tail ends it too).
    Result<bool> next(Record& record);
    // Set once a torn tail was reached: what was cut off, as a warning for the user.
    const std::optional<std::string>& tornTail() const { return tornTail_; }
    std::uint64_t records() const { return records_; }
    const std::filesystem::path& path() const { return path_; }

private:
    RecordReader() = default;
    struct CloseFile {
        void operator()(std::FILE* f) const { std::fclose(f); }
    };
    Result<bool> torn(std::uint64_t offset, const char* what);

    std::filesystem::path path_;
    std::unique_ptr<std::FILE, CloseFile> file_;
    nlohmann::json header_;
    std::uint64_t size_ = 0;
    std::uint64_t offset_ = 0;
    std::uint64_t records_ = 0;
    bool ended_ = false;
    std::optional<std::string> tornTail_;
};

} // namespace vkface::capture
