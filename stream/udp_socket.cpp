#include "stream/udp_socket.hpp"

#include <fmt/format.h>

#include <arpa/inet.h>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace vkface::stream {

namespace {

Result<sockaddr_in> resolve(const Endpoint& e) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(e.port);
    if (inet_pton(AF_INET, e.host.c_str(), &address.sin_addr) == 1) {
        return address;
    }
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    if (const int rc = getaddrinfo(e.host.c_str(), nullptr, &hints, &found); rc != 0 || !found) {
        return makeError(fmt::format("cannot resolve the host '{}' to an IPv4 address: {}", e.host, gai_strerror(rc)));
    }
    address.sin_addr = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
    freeaddrinfo(found);
    return address;
}

Result<int> openSocket() {
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        return makeError(fmt::format("cannot create a UDP socket: {}", std::strerror(errno)));
    }
    return fd;
}

} // namespace

std::string Endpoint::describe() const {
    return fmt::format("{}:{}", host, port);
}

Result<Endpoint> parseEndpoint(std::string_view text, std::string_view defaultHost) {
    Endpoint e{std::string(defaultHost), 0};
    std::string_view portText = text;
    if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
        e.host = std::string(text.substr(0, colon));
        portText = text.substr(colon + 1);
        if (e.host.empty()) {
            return makeError(fmt::format("'{}' has an empty address before the ':'; write ADDR:PORT or PORT", text));
        }
    }
    unsigned port = 0;
    const auto [end, ec] = std::from_chars(portText.data(), portText.data() + portText.size(), port);
    if (ec != std::errc() || end != portText.data() + portText.size() || portText.empty() || port > 65535) {
        return makeError(fmt::format("'{}' is not [ADDR:]PORT with a port from 0 to 65535", text));
    }
    e.port = static_cast<std::uint16_t>(port);
    return e;
}

Result<UdpSocket> UdpSocket::connectTo(const Endpoint& to) {
    if (to.port == 0) {
        return makeError(fmt::format("cannot send to {}: port 0 is not a destination", to.describe()));
    }
    VKFACE_ASSIGN(const sockaddr_in address, resolve(to));
    VKFACE_ASSIGN(const int fd, openSocket());
    UdpSocket socket(fd);
    // Connected, so that send() needs no address and an ICMP "port unreachable" comes back as ECONNREFUSED
    // on a later send (counted and ignored) instead of piling up.
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        return makeError(fmt::format("cannot send to {}: {}", to.describe(), std::strerror(errno)));
    }
    return socket;
}

Result<UdpSocket> UdpSocket::bindTo(const Endpoint& at) {
    VKFACE_ASSIGN(const sockaddr_in address, resolve(at));
    VKFACE_ASSIGN(const int fd, openSocket());
    UdpSocket socket(fd);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        const int error = errno;
        return makeError(fmt::format("cannot listen on {}: {}{}", at.describe(), std::strerror(error),
                                     error == EADDRINUSE ? " (another program has it: choose another port)" : ""));
    }
    return socket;
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept
    : fd_(other.fd_) {
    other.fd_ = -1;
}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
    if (this != &other) {
        if (fd_ >= 0) {
            ::close(fd_);
        }
        fd_ = other.fd_;
        other.fd_ = -1;
    }
    return *this;
}

UdpSocket::~UdpSocket() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

bool UdpSocket::send(std::span<const std::uint8_t> bytes) {
    VKFACE_CHECK(fd_ >= 0);
    return ::send(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
}

std::optional<std::size_t> UdpSocket::receive(std::span<std::uint8_t> buffer) {
    VKFACE_CHECK(fd_ >= 0);
    // A few tries: an error queued on the socket (an ICMP reply) is reported once and then cleared.
    for (int attempt = 0; attempt < 8; ++attempt) {
        // MSG_TRUNC: the datagram's real length, so that an oversized one is seen as such.
        const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC);
        if (n >= 0) {
            return static_cast<std::size_t>(n);
        }
        if (errno == EINTR) {
            continue;
        }
        // EAGAIN: nothing waiting. Anything else (an ICMP error queued on the socket) is not a datagram.
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
            return std::nullopt;
        }
    }
    return std::nullopt;
}

bool UdpSocket::waitReadable(std::chrono::milliseconds timeout) {
    VKFACE_CHECK(fd_ >= 0);
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, static_cast<int>(timeout.count()));
    return rc > 0 && (p.revents & POLLIN) != 0;
}

std::uint16_t UdpSocket::localPort() const {
    sockaddr_in address{};
    socklen_t size = sizeof address;
    if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &size) != 0) {
        return 0;
    }
    return ntohs(address.sin_port);
}

} // namespace vkface::stream
