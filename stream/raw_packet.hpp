// The raw weights packet: one UDP datagram per frame carrying the rig's 57 weights, the way the paper
// streamed its weights to the renderer. 264 bytes, every field little-endian:
//
//   offset  size  field
//        0     4  magic, the bytes "VKFW"
//        4     2  version, 1
//        6     2  count of weights, 57 (rig::kShapeCount)
//        8     4  sender id: random and nonzero, fixed for the life of one sender
//       12     4  reserved, 0
//       16     8  sequence number, uint64, +1 per packet of one sender (a gap means packets were lost)
//       24     8  time in seconds on the sender's steady clock, float64, finite
//       32   228  the weights in rig order, float32, each finite and in [0, 1]
//      260     4  CRC-32 (IEEE 802.3, as zlib's crc32) of bytes 0..259
//
// decodeRawPacket checks one datagram on its own; RawPacketFilter adds the rules across packets (sequence
// and sender) and counts every drop by its reason. Neither trusts anything in the bytes: each check runs
// before the field it guards is used, so hostile input is dropped and counted, never a crash.
#pragma once

#include "rig/rig.hpp"

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>

namespace vkface::stream {

constexpr std::array<std::uint8_t, 4> kRawMagic{'V', 'K', 'F', 'W'};
constexpr std::uint16_t kRawVersion = 1;
constexpr std::size_t kRawHeaderBytes = 32;
constexpr std::size_t kRawPacketBytes = kRawHeaderBytes + 4 * rig::kShapeCount + 4; // 264
constexpr std::uint16_t kDefaultRawPort = 9870;

struct RawFrame {
    std::uint32_t senderId = 0;
    std::uint64_t sequence = 0;
    double time = 0.0;
    std::array<float, rig::kShapeCount> weights{};
};

using RawPacket = std::array<std::uint8_t, kRawPacketBytes>;

// The bytes of `frame` (whose fields must already be valid: finite time, weights in [0, 1]).
RawPacket encodeRawPacket(const RawFrame& frame);

// Why a datagram was dropped, in the order the checks run.
enum class RawDrop : std::uint8_t {
    Size,        // not exactly kRawPacketBytes long
    Magic,       // not "VKFW"
    Version,     // a version this build does not read
    Count,       // a weight count other than the rig's
    Checksum,    // CRC-32 mismatch: corrupted or forged carelessly
    Reserved,    // reserved bits set, or a zero sender id
    Time,        // NaN or infinite time
    Weight,      // a NaN, infinite or out-of-range weight
    Replayed,    // a sequence number not newer than the last accepted one from this sender
    Jump,        // a sequence number implausibly far ahead (more than kMaxSequenceJump)
    OtherSender, // a second sender while the first is still sending
};
constexpr std::size_t kRawDropReasons = 11;
// Further ahead than one sender gets in 18 minutes at 60 fps, and a live sender cannot skip that many within
// switchAfter: such a packet is forged, and following it would lock the real sender out.
constexpr std::uint64_t kMaxSequenceJump = 1u << 16;
const char* rawDropName(RawDrop reason); // "size", "magic", ...

// One datagram on its own: the frame, or why it is not one (never Replayed or OtherSender).
std::variant<RawFrame, RawDrop> decodeRawPacket(std::span<const std::uint8_t> bytes);

struct RawStats {
    std::uint64_t received = 0; // datagrams offered
    std::uint64_t accepted = 0;
    std::uint64_t missed = 0;  // sequence numbers skipped by accepted packets (lost on the way)
    std::uint64_t senders = 0; // senders accepted in turn (1 for one sender, more after restarts)
    std::array<std::uint64_t, kRawDropReasons> dropped{};

    std::uint64_t droppedTotal() const;
    std::uint64_t droppedFor(RawDrop reason) const { return dropped[static_cast<std::size_t>(reason)]; }
    // "received 120, accepted 117, dropped 3 (checksum 2, replayed 1), missed 0"
    std::string describe() const;
};

// The rules across packets. The filter follows one sender at a time: the first valid packet's sender id,
// then only that sender's packets with increasing sequence numbers (at most kMaxSequenceJump ahead). A
// packet of another sender is dropped while the followed one is live; once it has been silent for
// `switchAfter`, any valid packet is accepted and its sender followed from then on (a restarted program
// has a new sender id and starts its sequence again).
class RawPacketFilter {
public:
    using Clock = std::chrono::steady_clock;

    explicit RawPacketFilter(std::chrono::milliseconds switchAfter = std::chrono::milliseconds(1000))
        : switchAfter_(switchAfter) {}

    // The frame if the datagram is accepted; otherwise it is counted under its reason.
    std::variant<RawFrame, RawDrop> offer(std::span<const std::uint8_t> bytes, Clock::time_point now);

    const RawStats& stats() const { return stats_; }

private:
    std::chrono::milliseconds switchAfter_;
    RawStats stats_;
    bool following_ = false;
    std::uint32_t senderId_ = 0;
    std::uint64_t lastSequence_ = 0;
    Clock::time_point lastAccepted_{};
};

} // namespace vkface::stream
