#include "synth/speech.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fmt/format.h>
#include <mutex>
#include <string>
#include <vector>

namespace vkface::synth {

namespace {

// The child's message: a status byte, then either an error text or the audio and the phonemes.
class Writer {
public:
    template <typename T>
    void put(const T& value) {
        bytes(&value, sizeof value);
    }
    void bytes(const void* data, std::size_t size) {
        const auto* p = static_cast<const char*>(data);
        buffer_.insert(buffer_.end(), p, p + size);
    }
    void text(std::string_view s) {
        put(static_cast<std::uint64_t>(s.size()));
        bytes(s.data(), s.size());
    }
    bool send(int fd) const {
        for (std::size_t done = 0; done < buffer_.size();) {
            const ssize_t n = ::write(fd, buffer_.data() + done, buffer_.size() - done);
            if (n < 0 && errno == EINTR) {
                continue;
            }
            if (n <= 0) {
                return false;
            }
            done += static_cast<std::size_t>(n);
        }
        return true;
    }

private:
    std::vector<char> buffer_;
};

class Reader {
public:
    explicit Reader(std::vector<char> data)
        : data_(std::move(data)) {}
    template <typename T>
    bool get(T& value) {
        return bytes(&value, sizeof value);
    }
    bool bytes(void* out, std::size_t size) {
        if (data_.size() - at_ < size) {
            return false;
        }
        std::memcpy(out, data_.data() + at_, size);
        at_ += size;
        return true;
    }
    bool text(std::string& s) {
        std::uint64_t size = 0;
        if (!get(size) || data_.size() - at_ < size) {
            return false;
        }
        s.assign(data_.data() + at_, size);
        at_ += size;
        return true;
    }
    bool done() const { return at_ == data_.size(); }

private:
    std::vector<char> data_;
    std::size_t at_ = 0;
};

[[noreturn]] void childSpeaks(int fd, std::string_view text, const align::Voice& voice) {
    Writer w;
    Result<align::SpokenSentence> spoken = align::speak(text, voice);
    if (!spoken) {
        w.put(std::uint8_t{0});
        w.text(spoken.error().message);
    } else {
        const align::SpokenSentence& s = spoken.value();
        w.put(std::uint8_t{1});
        w.put(static_cast<std::int32_t>(s.audio.sampleRate));
        w.put(static_cast<std::uint64_t>(s.audio.samples.size()));
        w.bytes(s.audio.samples.data(), s.audio.samples.size() * sizeof(float));
        w.put(static_cast<std::uint64_t>(s.phonemes.size()));
        for (const align::Phoneme& p : s.phonemes) {
            w.text(p.name);
            w.put(p.onset);
        }
    }
    const bool sent = w.send(fd);
    ::close(fd);
    ::_exit(sent ? 0 : 3); // no atexit handlers, no destructors of the parent's objects
}

Result<align::SpokenSentence> decode(std::vector<char> data, std::string_view text) {
    Reader r(std::move(data));
    std::uint8_t ok = 0;
    const auto broken = [&] {
        return makeError(fmt::format("espeak-ng's process sent a truncated result for \"{}\"", text));
    };
    if (!r.get(ok)) {
        return broken();
    }
    if (ok == 0) {
        std::string message;
        return r.text(message) ? makeError(message) : broken();
    }
    align::SpokenSentence s;
    std::int32_t rate = 0;
    std::uint64_t samples = 0, phonemes = 0;
    if (!r.get(rate) || !r.get(samples) || samples > (std::uint64_t{1} << 34)) {
        return broken();
    }
    s.audio.sampleRate = rate;
    s.audio.samples.resize(samples);
    if (!r.bytes(s.audio.samples.data(), samples * sizeof(float)) || !r.get(phonemes)) {
        return broken();
    }
    for (std::uint64_t k = 0; k < phonemes; ++k) {
        align::Phoneme p;
        if (!r.text(p.name) || !r.get(p.onset)) {
            return broken();
        }
        s.phonemes.push_back(std::move(p));
    }
    if (!r.done()) {
        return broken();
    }
    return s;
}

} // namespace

Result<align::SpokenSentence> speakFresh(std::string_view text, const align::Voice& voice) {
    // One child at a time: the children need nothing from each other, but the pipes and waits stay simple.
    static std::mutex mutex;
    std::lock_guard lock(mutex);
    int fds[2] = {-1, -1};
    if (::pipe(fds) != 0) {
        return makeError(fmt::format("cannot create a pipe for espeak-ng: {}", std::strerror(errno)));
    }
    const pid_t pid = ::fork();
    if (pid < 0) {
        const int error = errno;
        ::close(fds[0]);
        ::close(fds[1]);
        return makeError(fmt::format("cannot start a process for espeak-ng: {}", std::strerror(error)));
    }
    if (pid == 0) {
        ::close(fds[0]);
        childSpeaks(fds[1], text, voice);
    }
    ::close(fds[1]);
    std::vector<char> data;
    char chunk[1 << 16];
    int readError = 0;
    for (;;) {
        const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n < 0) {
            readError = errno;
        }
        if (n <= 0) {
            break;
        }
        data.insert(data.end(), chunk, chunk + n);
    }
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            return makeError(fmt::format("waiting for espeak-ng's process failed: {}", std::strerror(errno)));
        }
    }
    if (readError != 0) {
        return makeError(fmt::format("reading from espeak-ng's process failed: {}", std::strerror(readError)));
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        return makeError(fmt::format("espeak-ng's process for \"{}\" failed (status {})", text, status));
    }
    return decode(std::move(data), text);
}

} // namespace vkface::synth
