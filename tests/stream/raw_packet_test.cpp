// The raw weights packet: its bytes, each reason a datagram is dropped, the rules across packets, and
// random and mutated datagrams (all dropped and counted, none crash), plus the corpus the fuzzer keeps.
#include "stream/raw_packet.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <zlib.h>

namespace vkface::stream {
namespace {

using Clock = RawPacketFilter::Clock;
using std::chrono::milliseconds;

RawFrame sampleFrame(std::uint64_t sequence = 7, std::uint32_t sender = 0x1234abcd) {
    RawFrame f;
    f.senderId = sender;
    f.sequence = sequence;
    f.time = 12.25;
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        f.weights[i] = static_cast<float>(i) / static_cast<float>(rig::kShapeCount - 1);
    }
    return f;
}

void resign(RawPacket& p) {
    const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), p.data(), kRawPacketBytes - 4));
    for (int i = 0; i < 4; ++i) {
        p[kRawPacketBytes - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    }
}

void putFloat(RawPacket& p, std::size_t offset, float v) {
    const auto bits = std::bit_cast<std::uint32_t>(v);
    for (int i = 0; i < 4; ++i) {
        p[offset + i] = static_cast<std::uint8_t>(bits >> (8 * i));
    }
}

RawDrop dropOf(std::span<const std::uint8_t> bytes) {
    auto decoded = decodeRawPacket(bytes);
    EXPECT_TRUE(std::holds_alternative<RawDrop>(decoded));
    return std::holds_alternative<RawDrop>(decoded) ? std::get<RawDrop>(decoded) : RawDrop::Size;
}

TEST(RawPacket, LayoutIsTheDocumentedOne) {
    const RawPacket p = encodeRawPacket(sampleFrame());
    ASSERT_EQ(p.size(), 264u);
    EXPECT_EQ(std::string(p.begin(), p.begin() + 4), "VKFW");
    EXPECT_EQ(p[4], 1);
    EXPECT_EQ(p[5], 0);
    EXPECT_EQ(p[6], 57);
    EXPECT_EQ(p[8], 0xcd); // sender id, little-endian
    EXPECT_EQ(p[11], 0x12);
    EXPECT_EQ(p[16], 7); // sequence
    double time = 0;
    std::uint64_t timeBits = 0;
    for (int i = 0; i < 8; ++i) {
        timeBits |= std::uint64_t(p[24 + i]) << (8 * i);
    }
    time = std::bit_cast<double>(timeBits);
    EXPECT_EQ(time, 12.25);
    std::uint32_t lastWeight = 0;
    for (int i = 0; i < 4; ++i) {
        lastWeight |= std::uint32_t(p[32 + 56 * 4 + i]) << (8 * i);
    }
    EXPECT_EQ(std::bit_cast<float>(lastWeight), 1.0f);
}

TEST(RawPacket, RoundTripsExactly) {
    const RawFrame f = sampleFrame(1ull << 40);
    const RawPacket p = encodeRawPacket(f);
    auto decoded = decodeRawPacket(p);
    ASSERT_TRUE(std::holds_alternative<RawFrame>(decoded));
    const RawFrame& g = std::get<RawFrame>(decoded);
    EXPECT_EQ(g.senderId, f.senderId);
    EXPECT_EQ(g.sequence, f.sequence);
    EXPECT_EQ(g.time, f.time);
    EXPECT_EQ(g.weights, f.weights);
}

TEST(RawPacket, EachMalformationHasItsReason) {
    const RawPacket good = encodeRawPacket(sampleFrame());
    EXPECT_EQ(dropOf(std::span(good).first(263)), RawDrop::Size);
    EXPECT_EQ(dropOf({}), RawDrop::Size);
    std::vector<std::uint8_t> longer(good.begin(), good.end());
    longer.push_back(0);
    EXPECT_EQ(dropOf(longer), RawDrop::Size);

    auto mutated = [&](auto change, bool sign) {
        RawPacket p = good;
        change(p);
        if (sign) {
            resign(p);
        }
        return dropOf(p);
    };
    EXPECT_EQ(mutated([](RawPacket& p) { p[0] = 'X'; }, true), RawDrop::Magic);
    EXPECT_EQ(mutated([](RawPacket& p) { p[4] = 2; }, true), RawDrop::Version);
    EXPECT_EQ(mutated([](RawPacket& p) { p[6] = 56; }, true), RawDrop::Count);
    EXPECT_EQ(mutated([](RawPacket& p) { p[100] ^= 1; }, false), RawDrop::Checksum);
    EXPECT_EQ(mutated([](RawPacket& p) { p[263] ^= 0x80; }, false), RawDrop::Checksum);
    EXPECT_EQ(mutated([](RawPacket& p) { p[13] = 1; }, true), RawDrop::Reserved);
    EXPECT_EQ(mutated([](RawPacket& p) { std::fill(&p[8], &p[12], 0); }, true), RawDrop::Reserved);
    EXPECT_EQ(mutated([](RawPacket& p) { std::fill(&p[24], &p[32], 0xff); }, true), RawDrop::Time); // NaN
    const float bad[] = {std::numeric_limits<float>::quiet_NaN(),
                         std::numeric_limits<float>::infinity(),
                         -std::numeric_limits<float>::infinity(),
                         -0.001f,
                         1.001f,
                         3e38f};
    for (float w : bad) {
        EXPECT_EQ(mutated([w](RawPacket& p) { putFloat(p, 32 + 4 * 20, w); }, true), RawDrop::Weight) << w;
    }
}

TEST(RawPacketFilter, FollowsOneSenderWithIncreasingSequences) {
    RawPacketFilter filter(milliseconds(1000));
    const Clock::time_point t0 = Clock::now();
    auto offer = [&](std::uint64_t seq, std::uint32_t sender, milliseconds at) {
        return filter.offer(encodeRawPacket(sampleFrame(seq, sender)), t0 + at);
    };
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(10, 1, milliseconds(0))));
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(11, 1, milliseconds(10))));
    EXPECT_EQ(std::get<RawDrop>(offer(11, 1, milliseconds(20))), RawDrop::Replayed); // the same again
    EXPECT_EQ(std::get<RawDrop>(offer(3, 1, milliseconds(30))), RawDrop::Replayed);  // an old one
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(14, 1, milliseconds(40))));   // 12 and 13 lost
    EXPECT_EQ(std::get<RawDrop>(offer(15, 2, milliseconds(50))), RawDrop::OtherSender);
    EXPECT_EQ(std::get<RawDrop>(offer(14 + kMaxSequenceJump + 1, 1, milliseconds(60))), RawDrop::Jump);
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(14 + kMaxSequenceJump, 1, milliseconds(70))));
    // The sender goes quiet; a restarted one (new id, sequence from 0) is followed after a second.
    EXPECT_EQ(std::get<RawDrop>(offer(0, 3, milliseconds(1060))), RawDrop::OtherSender);
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(0, 3, milliseconds(1070))));
    EXPECT_TRUE(std::holds_alternative<RawFrame>(offer(1, 3, milliseconds(1080))));
    EXPECT_EQ(std::get<RawDrop>(offer(14 + kMaxSequenceJump + 1, 1, milliseconds(1090))), RawDrop::OtherSender);

    const RawStats& s = filter.stats();
    EXPECT_EQ(s.received, 12u);
    EXPECT_EQ(s.accepted, 6u);
    EXPECT_EQ(s.droppedTotal(), 6u);
    EXPECT_EQ(s.droppedFor(RawDrop::Replayed), 2u);
    EXPECT_EQ(s.droppedFor(RawDrop::OtherSender), 3u);
    EXPECT_EQ(s.droppedFor(RawDrop::Jump), 1u);
    EXPECT_EQ(s.missed, 2u + (kMaxSequenceJump - 1));
    EXPECT_EQ(s.senders, 2u);
    EXPECT_NE(s.describe().find("replayed 2"), std::string::npos) << s.describe();
}

// Every datagram is either accepted with valid contents or counted under one reason.
void expectAccounted(const RawPacketFilter& filter) {
    const RawStats& s = filter.stats();
    EXPECT_EQ(s.received, s.accepted + s.droppedTotal());
}

TEST(RawPacketFilter, RandomDatagramsAreAllDroppedAndCounted) {
    std::mt19937 rng(2016);
    RawPacketFilter filter;
    std::vector<std::uint8_t> bytes;
    for (int n = 0; n < 20000; ++n) {
        // Mostly the packet's own size, where only the checks past the size can catch them.
        const std::size_t size = n % 4 == 0 ? rng() % 600 : kRawPacketBytes;
        bytes.resize(size);
        for (auto& b : bytes) {
            b = static_cast<std::uint8_t>(rng());
        }
        if (n % 2 == 0 && size >= 4) {
            std::copy(kRawMagic.begin(), kRawMagic.end(), bytes.begin());
        }
        EXPECT_TRUE(std::holds_alternative<RawDrop>(filter.offer(bytes, Clock::now())));
    }
    EXPECT_EQ(filter.stats().accepted, 0u);
    EXPECT_EQ(filter.stats().received, 20000u);
    expectAccounted(filter);
}

TEST(RawPacketFilter, MutatedPacketsAreDroppedUnlessResignedAndStillValid) {
    std::mt19937 rng(57);
    RawPacketFilter filter(milliseconds(0)); // follow any valid packet, so that only the contents decide
    const RawPacket good = encodeRawPacket(sampleFrame());
    std::uint64_t resignedAccepted = 0;
    for (int n = 0; n < 20000; ++n) {
        RawPacket p = good;
        const int edits = 1 + static_cast<int>(rng() % 8);
        for (int e = 0; e < edits; ++e) {
            p[rng() % kRawPacketBytes] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        }
        if (p == good) {
            continue; // two flips of one bit
        }
        const bool resigned = n % 2 == 1; // a forger who knows the checksum
        if (resigned) {
            resign(p);
        }
        auto result = filter.offer(p, Clock::now() + std::chrono::seconds(n));
        if (const RawFrame* f = std::get_if<RawFrame>(&result)) {
            ASSERT_TRUE(resigned) << "a bit flip passed the checksum";
            ++resignedAccepted;
            EXPECT_TRUE(std::isfinite(f->time));
            for (float w : f->weights) {
                ASSERT_TRUE(w >= 0.0f && w <= 1.0f);
            }
        } else if (!resigned) {
            // The header's fixed fields are checked before the checksum.
            const RawDrop why = std::get<RawDrop>(result);
            EXPECT_TRUE(why == RawDrop::Checksum || why == RawDrop::Magic || why == RawDrop::Version ||
                        why == RawDrop::Count)
                << rawDropName(why);
        }
    }
    EXPECT_GT(resignedAccepted, 0u); // flips of weight bits that stay in range, of the sequence, ...
    expectAccounted(filter);
}

// The fuzzer's seeds and its findings (tests/fuzz/raw_packet_fuzz.cpp): a file named <reason>_... must be
// dropped for that reason, valid_... accepted.
TEST(RawPacketFilter, CorpusFilesGetTheReasonInTheirName) {
    const std::filesystem::path corpus = "tests/stream/raw_packet_corpus";
    ASSERT_TRUE(std::filesystem::is_directory(corpus));
    std::size_t files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
        const std::string name = entry.path().filename().string();
        if (name == "README.md") {
            continue;
        }
        std::ifstream in(entry.path(), std::ios::binary);
        const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const std::string expected = name.substr(0, name.find('_'));
        RawPacketFilter filter;
        auto result = filter.offer(bytes, Clock::now());
        const std::string got =
            std::holds_alternative<RawFrame>(result) ? "valid" : rawDropName(std::get<RawDrop>(result));
        EXPECT_EQ(got, expected) << name;
        ++files;
    }
    EXPECT_GE(files, 5u);
}

} // namespace
} // namespace vkface::stream
