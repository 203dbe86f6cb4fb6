// libFuzzer target: the raw weights packet's decoder and the listener's filter (stream/raw_packet.hpp). Any
// input must be dropped with a reason or accepted as a frame that re-encodes to exactly the same bytes, with
// a finite time and every weight in [0, 1]; nothing may crash. The filter keeps its state across inputs, with
// a clock that advances by an amount the input's last byte chooses, so the sequence and sender rules run too.
//   cmake --preset fuzz && cmake --build --preset fuzz --target raw_packet_fuzz
//   mkdir -p fuzz-out/raw fuzz-out/artifacts
//   build-fuzz/tests/fuzz/raw_packet_fuzz -max_total_time=300 -max_len=600 -dict=tests/fuzz/raw_packet.dict \
//       -artifact_prefix=fuzz-out/artifacts/ fuzz-out/raw tests/stream/raw_packet_corpus
#include "stream/raw_packet.hpp"

#include "core/check.hpp"

#include <cmath>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace vkface::stream;
    static RawPacketFilter filter(std::chrono::milliseconds(1000));
    static RawPacketFilter::Clock::time_point now{};
    now += std::chrono::milliseconds(size > 0 ? 10 * data[size - 1] : 1);

    const std::span<const std::uint8_t> bytes(data, size);
    const auto decoded = decodeRawPacket(bytes);
    if (const RawFrame* frame = std::get_if<RawFrame>(&decoded)) {
        VKFACE_CHECK(std::isfinite(frame->time) && frame->senderId != 0);
        for (float w : frame->weights) {
            VKFACE_CHECK(w >= 0.0f && w <= 1.0f);
        }
        const RawPacket again = encodeRawPacket(*frame);
        VKFACE_CHECK_MSG(size == again.size() && std::memcmp(again.data(), data, size) == 0,
                         "an accepted packet must re-encode to its own bytes");
    }
    const RawStats before = filter.stats();
    const auto offered = filter.offer(bytes, now);
    const RawStats& after = filter.stats();
    VKFACE_CHECK(after.received == before.received + 1);
    VKFACE_CHECK(after.accepted + after.droppedTotal() == after.received);
    // The filter accepts only what the decoder accepts.
    VKFACE_CHECK(!std::holds_alternative<RawFrame>(offered) || std::holds_alternative<RawFrame>(decoded));
    return 0;
}
