#include "stream/raw_packet.hpp"

#include "core/check.hpp"

#include <fmt/format.h>
#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace vkface::stream {

namespace {

static_assert(std::endian::native == std::endian::little || std::endian::native == std::endian::big);
static_assert(sizeof(float) == 4 && sizeof(double) == 8 && std::numeric_limits<float>::is_iec559);

constexpr std::size_t kCrcOffset = kRawPacketBytes - 4;

// Little-endian stores and loads, whatever the host's byte order.
template <class U>
void putLe(std::uint8_t* at, U value) {
    for (std::size_t i = 0; i < sizeof(U); ++i) {
        at[i] = static_cast<std::uint8_t>(value >> (8 * i));
    }
}
template <class U>
U getLe(const std::uint8_t* at) {
    U value = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) {
        value = static_cast<U>(value | (static_cast<U>(at[i]) << (8 * i)));
    }
    return value;
}

std::uint32_t crc(std::span<const std::uint8_t> bytes) {
    return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

bool validWeight(float w) {
    return std::isfinite(w) && w >= 0.0f && w <= 1.0f;
}

} // namespace

const char* rawDropName(RawDrop reason) {
    switch (reason) {
    case RawDrop::Size:
        return "size";
    case RawDrop::Magic:
        return "magic";
    case RawDrop::Version:
        return "version";
    case RawDrop::Count:
        return "count";
    case RawDrop::Checksum:
        return "checksum";
    case RawDrop::Reserved:
        return "reserved";
    case RawDrop::Time:
        return "time";
    case RawDrop::Weight:
        return "weight";
    case RawDrop::Replayed:
        return "replayed";
    case RawDrop::Jump:
        return "jump";
    case RawDrop::OtherSender:
        return "other-sender";
    }
    return "?";
}

RawPacket encodeRawPacket(const RawFrame& frame) {
    VKFACE_CHECK(frame.senderId != 0 && std::isfinite(frame.time));
    RawPacket p{};
    std::memcpy(p.data(), kRawMagic.data(), kRawMagic.size());
    putLe<std::uint16_t>(&p[4], kRawVersion);
    putLe<std::uint16_t>(&p[6], static_cast<std::uint16_t>(rig::kShapeCount));
    putLe<std::uint32_t>(&p[8], frame.senderId);
    putLe<std::uint32_t>(&p[12], 0);
    putLe<std::uint64_t>(&p[16], frame.sequence);
    putLe<std::uint64_t>(&p[24], std::bit_cast<std::uint64_t>(frame.time));
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        VKFACE_CHECK(validWeight(frame.weights[i]));
        putLe<std::uint32_t>(&p[kRawHeaderBytes + 4 * i], std::bit_cast<std::uint32_t>(frame.weights[i]));
    }
    putLe<std::uint32_t>(&p[kCrcOffset], crc(std::span(p).first(kCrcOffset)));
    return p;
}

std::variant<RawFrame, RawDrop> decodeRawPacket(std::span<const std::uint8_t> bytes) {
    // Each check reads only bytes that an earlier one proved present.
    if (bytes.size() != kRawPacketBytes) {
        return RawDrop::Size;
    }
    const std::uint8_t* p = bytes.data();
    if (std::memcmp(p, kRawMagic.data(), kRawMagic.size()) != 0) {
        return RawDrop::Magic;
    }
    if (getLe<std::uint16_t>(p + 4) != kRawVersion) {
        return RawDrop::Version;
    }
    if (getLe<std::uint16_t>(p + 6) != rig::kShapeCount) {
        return RawDrop::Count;
    }
    if (getLe<std::uint32_t>(p + kCrcOffset) != crc(bytes.first(kCrcOffset))) {
        return RawDrop::Checksum;
    }
    RawFrame frame;
    frame.senderId = getLe<std::uint32_t>(p + 8);
    if (frame.senderId == 0 || getLe<std::uint32_t>(p + 12) != 0) {
        return RawDrop::Reserved;
    }
    frame.sequence = getLe<std::uint64_t>(p + 16);
    frame.time = std::bit_cast<double>(getLe<std::uint64_t>(p + 24));
    if (!std::isfinite(frame.time)) {
        return RawDrop::Time;
    }
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        frame.weights[i] = std::bit_cast<float>(getLe<std::uint32_t>(p + kRawHeaderBytes + 4 * i));
        if (!validWeight(frame.weights[i])) {
            return RawDrop::Weight;
        }
    }
    return frame;
}

std::uint64_t RawStats::droppedTotal() const {
    std::uint64_t n = 0;
    for (std::uint64_t d : dropped) {
        n += d;
    }
    return n;
}

std::string RawStats::describe() const {
    std::string reasons;
    for (std::size_t i = 0; i < kRawDropReasons; ++i) {
        if (dropped[i] != 0) {
            reasons +=
                fmt::format("{}{} {}", reasons.empty() ? "" : ", ", rawDropName(static_cast<RawDrop>(i)), dropped[i]);
        }
    }
    return fmt::format("received {}, accepted {}, dropped {}{}, missed {}", received, accepted, droppedTotal(),
                       reasons.empty() ? "" : " (" + reasons + ")", missed);
}

std::variant<RawFrame, RawDrop> RawPacketFilter::offer(std::span<const std::uint8_t> bytes, Clock::time_point now) {
    ++stats_.received;
    std::variant<RawFrame, RawDrop> decoded = decodeRawPacket(bytes);
    if (const RawFrame* frame = std::get_if<RawFrame>(&decoded)) {
        const bool live = following_ && now - lastAccepted_ < switchAfter_;
        if (live && frame->senderId != senderId_) {
            decoded = RawDrop::OtherSender;
        } else if (live && frame->sequence <= lastSequence_) {
            decoded = RawDrop::Replayed;
        } else if (live && frame->sequence - lastSequence_ > kMaxSequenceJump) {
            decoded = RawDrop::Jump;
        } else {
            if (live) {
                stats_.missed += frame->sequence - lastSequence_ - 1;
            } else if (!following_ || frame->senderId != senderId_) {
                ++stats_.senders;
            }
            following_ = true;
            senderId_ = frame->senderId;
            lastSequence_ = frame->sequence;
            lastAccepted_ = now;
            ++stats_.accepted;
            return decoded;
        }
    }
    ++stats_.dropped[static_cast<std::size_t>(std::get<RawDrop>(decoded))];
    return decoded;
}

} // namespace vkface::stream
