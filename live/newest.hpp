// A one-item mailbox between two threads where the newest item wins: put() never waits, and an item not yet
// taken when the next comes is replaced and counted. For the render thread's jobs: the avatar is drawn from
// the newest weights, and inference never waits for it. Thread-safe: one producer, one consumer.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace vkface::live {

template <class T>
class Newest {
public:
    void put(T item) {
        {
            std::lock_guard lock(mutex_);
            superseded_ += item_ ? 1 : 0;
            item_ = std::move(item);
        }
        ready_.notify_one();
    }
    // No more items; take() returns nullopt at once when empty.
    void close() {
        {
            std::lock_guard lock(mutex_);
            closed_ = true;
        }
        ready_.notify_all();
    }
    // The item if one comes within `wait`; nullopt on a timeout or once closed and empty (see closed()).
    std::optional<T> take(std::chrono::milliseconds wait) {
        std::unique_lock lock(mutex_);
        ready_.wait_for(lock, wait, [this] { return item_.has_value() || closed_; });
        std::optional<T> out = std::move(item_);
        item_.reset();
        return out;
    }
    bool closed() const {
        std::lock_guard lock(mutex_);
        return closed_ && !item_;
    }
    std::uint64_t superseded() const {
        std::lock_guard lock(mutex_);
        return superseded_;
    }

private:
    mutable std::mutex mutex_;
    std::condition_variable ready_;
    std::optional<T> item_;
    bool closed_ = false;
    std::uint64_t superseded_ = 0;
};

} // namespace vkface::live
