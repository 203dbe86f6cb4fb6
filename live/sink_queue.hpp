// A sink on its own thread behind a bounded queue that drops: inference offers an item and goes on at once;
// when the queue is full (the disk or the network is slower than the cameras) the item is dropped and
// counted, never waited for. The first error a sink returns stops that sink (its later items are counted
// as dropped) and is reported by finish().
//
// Thread-safe: offer() from any thread (the pipeline offers from the mouth and eye threads, one at a time, so
// that each sink gets the records in order: weight_output.hpp); finish() once, after the last offer.
#pragma once

#include "core/result.hpp"
#include "live/clock.hpp"
#include "live/thread_priority.hpp"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace vkface::live {

struct SinkCounts {
    std::uint64_t offered = 0;
    std::uint64_t written = 0;
    std::uint64_t dropped = 0; // the queue was full, or the sink had failed
};

template <class Item>
class SinkQueue {
public:
    using Consume = std::function<Result<void>(Item& item)>;
    using Finish = std::function<Result<void>()>;

    SinkQueue(std::string name, std::size_t capacity, Consume consume, Finish finish = {})
        : name_(std::move(name))
        , capacity_(capacity)
        , consume_(std::move(consume))
        , finish_(std::move(finish)) {
        VKFACE_CHECK(capacity_ > 0);
        thread_ = std::thread([this] { drain(); });
    }
    SinkQueue(const SinkQueue&) = delete;
    SinkQueue& operator=(const SinkQueue&) = delete;
    ~SinkQueue() { (void)finish(); }

    // False when the item was dropped.
    bool offer(Item item) {
        {
            std::lock_guard lock(mutex_);
            ++counts_.offered;
            if (failed_ || closed_ || queue_.size() >= capacity_) {
                ++counts_.dropped;
                return false;
            }
            queue_.push_back(std::move(item));
        }
        wake_.notify_one();
        return true;
    }

    // Writes what is queued, stops the thread and finishes the sink; the first error of either.
    Result<void> finish() {
        {
            std::lock_guard lock(mutex_);
            if (finished_) {
                return error_ ? Result<void>(*error_) : Result<void>();
            }
            finished_ = true;
            closed_ = true;
        }
        wake_.notify_one();
        thread_.join();
        if (finish_) {
            Result<void> r = finish_();
            std::lock_guard lock(mutex_);
            if (!r && !error_) {
                error_ = std::move(r).error().context(name_);
            }
        }
        std::lock_guard lock(mutex_);
        return error_ ? Result<void>(*error_) : Result<void>();
    }

    SinkCounts counts() const {
        std::lock_guard lock(mutex_);
        return counts_;
    }
    std::optional<Error> error() const {
        std::lock_guard lock(mutex_);
        return error_;
    }
    const std::string& name() const { return name_; }

private:
    void drain() {
        nameThread("vkface-sink");
        std::unique_lock lock(mutex_);
        for (;;) {
            wake_.wait(lock, [this] { return closed_ || !queue_.empty(); });
            if (queue_.empty()) {
                return; // closed and drained
            }
            Item item = std::move(queue_.front());
            queue_.pop_front();
            if (failed_) {
                ++counts_.dropped;
                continue;
            }
            lock.unlock();
            Result<void> r = consume_(item);
            lock.lock();
            if (r) {
                ++counts_.written;
            } else {
                ++counts_.dropped;
                failed_ = true;
                error_ = std::move(r).error().context(name_);
            }
        }
    }

    std::string name_;
    std::size_t capacity_;
    Consume consume_;
    Finish finish_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<Item> queue_;
    SinkCounts counts_;
    bool closed_ = false;
    bool failed_ = false;
    bool finished_ = false;
    std::optional<Error> error_;
    std::thread thread_; // last: started once everything it reads exists
};

} // namespace vkface::live
