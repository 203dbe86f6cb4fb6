// libFuzzer target: the raw weights packet's decoder and the listener's filter (stream/raw_packet.hpp). Any
// input must be dropped with a reason or accepted as a frame that re-encodes to exactly the same bytes, with
// a finite time and every weight in [0, 1]; nothing may crash. The filter keeps its state across inputs, with
// a clock that advances by an amount the input's last byte chooses, so the sequence and sender rules run too.
// Each packet-sized input is also tried with its checksum made right (a forger's packet).
//   cmake --preset fuzz && cmake --build --preset fuzz --target raw_packet_fuzz
//   mkdir -p fuzz-out/raw fuzz-out/artifacts
//   build-fuzz/tests/fuzz/raw_packet_fuzz -max_total_time=300 -max_len=600 -dict=tests/fuzz/raw_packet.dict \
//       -artifact_prefix=fuzz-out/artifacts/ fuzz-out/raw tests/stream/raw_packet_corpus
#include "stream/raw_packet.hpp"

#include "core/check.hpp"

#include <cmath>
#include <cstring>
#include <zlib.h>

namespace {

using namespace vkface::stream;

RawPacketFilter gFilter(std::chrono::milliseconds(1000));

void exercise(std::span<const std::uint8_t> bytes, RawPacketFilter::Clock::time_point now) {
    const auto decoded = decodeRawPacket(bytes);
    if (const RawFrame* frame = std::get_if<RawFrame>(&decoded)) {
        VKFACE_CHECK(std::isfinite(frame->time) && frame->senderId != 0);
        for (float w : frame->weights) {
            VKFACE_CHECK(w >= 0.0f && w <= 1.0f);
        }
        const RawPacket again = encodeRawPacket(*frame);
        VKFACE_CHECK_MSG(bytes.size() == again.size() && std::memcmp(again.data(), bytes.data(), bytes.size()) == 0,
                         "an accepted packet must re-encode to its own bytes");
    }
    const RawStats before = gFilter.stats();
    const auto offered = gFilter.offer(bytes, now);
    const RawStats& after = gFilter.stats();
    VKFACE_CHECK(after.received == before.received + 1);
    VKFACE_CHECK(after.accepted + after.droppedTotal() == after.received);
    // The filter accepts only what the decoder accepts.
    VKFACE_CHECK(!std::holds_alternative<RawFrame>(offered) || std::holds_alternative<RawFrame>(decoded));
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static RawPacketFilter::Clock::time_point now{};
    now += std::chrono::milliseconds(size > 0 ? 10 * data[size - 1] : 1);
    exercise({data, size}, now);
    // Mutations almost never keep the checksum right, so a packet-sized input goes through again with its
    // checksum made right: the checks past it (reserved, time, weights, sequence, sender) see every input.
    if (size == kRawPacketBytes) {
        RawPacket resigned;
        std::memcpy(resigned.data(), data, size);
        const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), resigned.data(), size - 4));
        for (std::size_t i = 0; i < 4; ++i) {
            resigned[size - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
        }
        exercise(resigned, now);
    }
    return 0;
}
