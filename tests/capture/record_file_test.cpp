#include "capture/record_file.hpp"
#include "tests/capture/fakes.hpp"

#include <cerrno>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace vkface::capture {
namespace {

using testing::FullDisk;
using testing::TempDir;

std::vector<std::uint8_t> payloadFor(std::uint64_t i) {
    std::vector<std::uint8_t> p(17 + (i * 37) % 300);
    for (std::size_t k = 0; k < p.size(); ++k) {
        p[k] = static_cast<std::uint8_t>(i * 13 + k);
    }
    return p;
}

// Writes `count` data records (record i at time 1000 + i) and returns the file's size after each one.
std::vector<std::uint64_t> writeRecords(const std::filesystem::path& path, std::uint64_t count) {
    Result<RecordWriter> writer = RecordWriter::create(path, {{"stream", "test"}});
    EXPECT_TRUE(writer.ok());
    std::vector<std::uint64_t> ends;
    for (std::uint64_t i = 0; i < count; ++i) {
        EXPECT_TRUE(writer->append(RecordType::Data, 1000 + static_cast<std::int64_t>(i), payloadFor(i)).ok());
        ends.push_back(writer->bytes());
    }
    EXPECT_TRUE(writer->close().ok());
    return ends;
}

// Reads every record of `path`; fails the test on an error.
std::vector<Record> readAll(const std::filesystem::path& path, std::optional<std::string>* torn = nullptr) {
    Result<RecordReader> reader = RecordReader::open(path);
    EXPECT_TRUE(reader.ok()) << (reader.ok() ? "" : reader.error().message);
    std::vector<Record> records;
    if (!reader.ok()) {
        return records;
    }
    Record r;
    for (;;) {
        Result<bool> more = reader->next(r);
        EXPECT_TRUE(more.ok()) << (more.ok() ? "" : more.error().message);
        if (!more.ok() || !*more) {
            break;
        }
        records.push_back(r);
    }
    if (torn != nullptr) {
        *torn = reader->tornTail();
    }
    return records;
}

void truncateTo(const std::filesystem::path& path, std::uint64_t size) {
    std::filesystem::resize_file(path, size);
}

void overwriteByte(const std::filesystem::path& path, std::uint64_t offset, std::uint8_t value) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset));
    f.put(static_cast<char>(value));
}

TEST(RecordFile, RoundTripsRecordsAndTheirTimes) {
    TempDir dir;
    const auto path = dir / "s.vkrec";
    {
        Result<RecordWriter> writer = RecordWriter::create(path, {{"stream", "test"}, {"codec", "raw"}});
        ASSERT_TRUE(writer.ok()) << writer.error().message;
        for (std::uint64_t i = 0; i < 40; ++i) {
            ASSERT_TRUE(writer->append(RecordType::Data, -5 + static_cast<std::int64_t>(i) * 7, payloadFor(i)).ok());
            if (i == 20) {
                ASSERT_TRUE(writer->append(RecordType::Gap, 999, std::span<const std::uint8_t>()).ok());
            }
        }
        EXPECT_EQ(writer->records(), 41u);
        ASSERT_TRUE(writer->close().ok());
        EXPECT_EQ(writer->bytes(), std::filesystem::file_size(path));
    }
    Result<RecordReader> reader = RecordReader::open(path);
    ASSERT_TRUE(reader.ok());
    EXPECT_EQ(reader->header()["codec"], "raw");
    std::optional<std::string> torn;
    const std::vector<Record> records = readAll(path, &torn);
    ASSERT_EQ(records.size(), 41u);
    EXPECT_FALSE(torn);
    for (std::uint64_t i = 0, k = 0; i < 40; ++i, ++k) {
        EXPECT_EQ(records[k].type, RecordType::Data);
        EXPECT_EQ(records[k].timeNs, -5 + static_cast<std::int64_t>(i) * 7);
        EXPECT_EQ(records[k].payload, payloadFor(i));
        if (i == 20) {
            ++k;
            EXPECT_EQ(records[k].type, RecordType::Gap);
            EXPECT_EQ(records[k].timeNs, 999);
        }
    }
    // An existing file is never overwritten.
    EXPECT_FALSE(RecordWriter::create(path, {}).ok());
}

TEST(RecordFile, ATornTailAtAnyByteKeepsEveryWholeRecordWithAWarning) {
    TempDir dir;
    const auto original = dir / "original.vkrec";
    const std::vector<std::uint64_t> ends = writeRecords(original, 6);
    const auto cut = dir / "cut.vkrec";
    for (std::uint64_t size = ends[4] + 1; size < ends[5]; ++size) {
        std::filesystem::copy_file(original, cut, std::filesystem::copy_options::overwrite_existing);
        truncateTo(cut, size);
        std::optional<std::string> torn;
        const std::vector<Record> records = readAll(cut, &torn);
        ASSERT_EQ(records.size(), 5u) << "cut at " << size;
        EXPECT_EQ(records[4].payload, payloadFor(4));
        ASSERT_TRUE(torn) << "cut at " << size;
        EXPECT_NE(torn->find("cut off"), std::string::npos) << *torn;
        EXPECT_NE(torn->find("5 whole records"), std::string::npos) << *torn;
    }
    // Cut exactly between records: nothing is torn.
    std::filesystem::copy_file(original, cut, std::filesystem::copy_options::overwrite_existing);
    truncateTo(cut, ends[3]);
    std::optional<std::string> torn;
    EXPECT_EQ(readAll(cut, &torn).size(), 4u);
    EXPECT_FALSE(torn);
}

TEST(RecordFile, AZeroFilledTailIsTornNotCorrupt) {
    TempDir dir;
    const auto path = dir / "s.vkrec";
    const std::vector<std::uint64_t> ends = writeRecords(path, 3);
    std::filesystem::resize_file(path, ends.back() + 4096); // what a power cut can leave
    std::optional<std::string> torn;
    EXPECT_EQ(readAll(path, &torn).size(), 3u);
    EXPECT_TRUE(torn);
}

TEST(RecordFile, ADamagedRecordBeforeTheEndIsAnError) {
    TempDir dir;
    const auto path = dir / "s.vkrec";
    const std::vector<std::uint64_t> ends = writeRecords(path, 5);
    for (std::uint64_t offset : {ends[1] + 30, ends[1] + 2}) { // a payload byte, then the frame marker
        SCOPED_TRACE(offset);
        const auto damaged = dir / "damaged.vkrec";
        std::filesystem::copy_file(path, damaged, std::filesystem::copy_options::overwrite_existing);
        overwriteByte(damaged, offset, 0x5a);
        Result<RecordReader> reader = RecordReader::open(damaged);
        ASSERT_TRUE(reader.ok());
        Record r;
        ASSERT_TRUE(reader->next(r).value());
        ASSERT_TRUE(reader->next(r).value());
        Result<bool> bad = reader->next(r);
        ASSERT_FALSE(bad.ok());
        EXPECT_NE(bad.error().message.find("corrupt: record 2"), std::string::npos) << bad.error().message;
    }
}

TEST(RecordFile, RefusesFilesThatAreNotRecordings) {
    TempDir dir;
    Result<RecordReader> missing = RecordReader::open(dir / "absent.vkrec");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("absent.vkrec"), std::string::npos);

    const auto text = dir / "notes.txt";
    std::ofstream(text) << "these are not the frames you are looking for\n";
    Result<RecordReader> notOurs = RecordReader::open(text);
    ASSERT_FALSE(notOurs.ok());
    EXPECT_NE(notOurs.error().message.find("not a vkface recording"), std::string::npos);

    const auto path = dir / "s.vkrec";
    writeRecords(path, 1);
    truncateTo(path, 26);
    Result<RecordReader> cutHeader = RecordReader::open(path);
    ASSERT_FALSE(cutHeader.ok());
    EXPECT_NE(cutHeader.error().message.find("truncated"), std::string::npos) << cutHeader.error().message;
}

TEST(RecordFile, AFullDiskStopsTheWriterAndKeepsWholeRecords) {
    TempDir dir;
    const auto path = dir / "s.vkrec";
    FullDisk disk(5000);
    Result<RecordWriter> writer = RecordWriter::create(path, {{"stream", "test"}}, disk);
    ASSERT_TRUE(writer.ok());
    std::optional<Error> failure;
    std::uint64_t accepted = 0;
    for (std::uint64_t i = 0; i < 100 && !failure; ++i) {
        Result<void> r = writer->append(RecordType::Data, static_cast<std::int64_t>(i), payloadFor(i));
        if (r) {
            ++accepted;
        } else {
            failure = r.error();
        }
    }
    ASSERT_TRUE(failure);
    EXPECT_NE(failure->message.find("disk is full"), std::string::npos) << failure->message;
    EXPECT_NE(failure->message.find(std::to_string(accepted) + " whole records"), std::string::npos)
        << failure->message;
    // Later records are refused with the same error, and close() reports it too.
    EXPECT_FALSE(writer->append(RecordType::Data, 0, payloadFor(0)).ok());
    EXPECT_FALSE(writer->close().ok());
    std::optional<std::string> torn;
    const std::vector<Record> records = readAll(path, &torn);
    EXPECT_EQ(records.size(), accepted);
    EXPECT_FALSE(torn) << "the partial record was cut back";
    EXPECT_EQ(std::filesystem::file_size(path), writer->bytes());
}

TEST(RecordFile, SyncsAtMostOncePerIntervalAndOnClose) {
    TempDir dir;
    FullDisk disk(1u << 30);
    Result<RecordWriter> writer =
        RecordWriter::create(dir / "a.vkrec", {}, disk, RecordWriterOptions{3600 * 1'000'000'000LL});
    ASSERT_TRUE(writer.ok());
    for (std::uint64_t i = 0; i < 50; ++i) {
        ASSERT_TRUE(writer->append(RecordType::Data, 0, payloadFor(i)).ok());
    }
    EXPECT_EQ(disk.syncs(), 0);
    ASSERT_TRUE(writer->close().ok());
    EXPECT_EQ(disk.syncs(), 1);

    FullDisk eager(1u << 30);
    Result<RecordWriter> every = RecordWriter::create(dir / "b.vkrec", {}, eager, RecordWriterOptions{0});
    ASSERT_TRUE(every.ok());
    for (std::uint64_t i = 0; i < 5; ++i) {
        ASSERT_TRUE(every->append(RecordType::Data, 0, payloadFor(i)).ok());
    }
    EXPECT_EQ(eager.syncs(), 5);
}

TEST(RecordFile, AFileSizeLimitStopsTheWriterCleanly) {
    TempDir dir;
    const auto path = dir / "limited.vkrec";
    int pipeFds[2];
    ASSERT_EQ(pipe(pipeFds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        // As `vkface record` does: past the limit, write() fails with EFBIG instead of killing the process.
        std::signal(SIGXFSZ, SIG_IGN);
        rlimit limit{20000, 20000};
        setrlimit(RLIMIT_FSIZE, &limit);
        Result<RecordWriter> writer = RecordWriter::create(path, {{"stream", "test"}});
        std::string message = "no failure";
        int written = 0;
        for (std::uint64_t i = 0; writer.ok() && i < 10000; ++i) {
            Result<void> r = writer->append(RecordType::Data, 0, payloadFor(i));
            if (!r) {
                message = r.error().message;
                break;
            }
            ++written;
        }
        message = std::to_string(written) + "\n" + message;
        ssize_t ignored = write(pipeFds[1], message.data(), message.size());
        static_cast<void>(ignored);
        _exit(0);
    }
    close(pipeFds[1]);
    std::string report;
    char buffer[512];
    for (ssize_t n; (n = read(pipeFds[0], buffer, sizeof(buffer))) > 0;) {
        report.append(buffer, static_cast<std::size_t>(n));
    }
    close(pipeFds[0]);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    const std::size_t newline = report.find('\n');
    ASSERT_NE(newline, std::string::npos) << report;
    const auto written = std::stoul(report.substr(0, newline));
    EXPECT_NE(report.find("size limit"), std::string::npos) << report;
    EXPECT_GT(written, 10u);
    std::optional<std::string> torn;
    EXPECT_EQ(readAll(path, &torn).size(), written);
    EXPECT_FALSE(torn);
}

} // namespace
} // namespace vkface::capture
