#include "stream/raw_udp.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace vkface::stream {

Result<RawUdpSender> RawUdpSender::create(const RawSenderOptions& options) {
    RawUdpSender sender;
    VKFACE_ASSIGN(sender.socket_, UdpSocket::connectTo(options.to));
    std::random_device entropy;
    while (sender.senderId_ == 0) {
        sender.senderId_ = static_cast<std::uint32_t>(entropy());
    }
    return sender;
}

void RawUdpSender::send(std::span<const float, rig::kShapeCount> weights, double time) {
    RawFrame frame;
    frame.senderId = senderId_;
    frame.sequence = sequence_++;
    frame.time = std::isfinite(time) ? time : 0.0;
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        const float w = weights[i];
        const float sane = std::isnan(w) ? 0.0f : std::fmin(std::fmax(w, 0.0f), 1.0f);
        stats_.sanitized += sane != w ? 1 : 0;
        frame.weights[i] = sane;
    }
    const RawPacket packet = encodeRawPacket(frame);
    if (socket_.send(packet)) {
        ++stats_.sent;
    } else {
        ++stats_.unsent;
    }
}

Result<RawUdpListener> RawUdpListener::create(const RawListenerOptions& options) {
    RawUdpListener listener;
    VKFACE_ASSIGN(listener.socket_, UdpSocket::bindTo(options.bind));
    listener.endpoint_ = options.bind;
    listener.endpoint_.port = listener.socket_.localPort();
    listener.filter_ = RawPacketFilter(options.switchAfter);
    return listener;
}

std::optional<RawFrame> RawUdpListener::poll() {
    // Larger than a valid packet, so that a longer datagram cannot pass for one by being cut off.
    std::array<std::uint8_t, 2 * kRawPacketBytes> buffer;
    std::optional<RawFrame> newest;
    while (std::optional<std::size_t> size = socket_.receive(buffer)) {
        // A datagram longer than the buffer is cut off at its length, which is still the wrong size.
        const std::size_t kept = std::min(*size, buffer.size());
        std::variant<RawFrame, RawDrop> result =
            filter_.offer(std::span(buffer).first(kept), RawPacketFilter::Clock::now());
        if (RawFrame* frame = std::get_if<RawFrame>(&result)) {
            newest = *frame;
        }
    }
    return newest;
}

std::optional<RawFrame> RawUdpListener::wait(std::chrono::milliseconds timeout) {
    socket_.waitReadable(timeout);
    return poll();
}

} // namespace vkface::stream
