// Who may use the device stage (the model and the renderer) while the inference and render threads run:
// each stage's work holds a Use, and a thread that found the device lost replaces the stage (a fresh
// lavapipe device) once no Use is held. The others' Uses wait for the replacement; a second thread that found
// the same loss finds it replaced and goes on. New Uses wait while a replacement waits, so it cannot starve.
#pragma once

#include "core/result.hpp"

#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace vkface::live {

class StageGuard {
public:
    class Use {
    public:
        explicit Use(StageGuard& guard)
            : guard_(guard) {
            std::unique_lock lock(guard_.mutex_);
            guard_.changed_.wait(lock, [this] { return !guard_.replacing_; });
            ++guard_.users_;
            generation_ = guard_.generation_;
        }
        ~Use() {
            {
                std::lock_guard lock(guard_.mutex_);
                --guard_.users_;
            }
            guard_.changed_.notify_all();
        }
        Use(const Use&) = delete;
        Use& operator=(const Use&) = delete;
        // Which stage this Use works on: the count of replacements before it.
        std::uint64_t generation() const { return generation_; }

    private:
        StageGuard& guard_;
        std::uint64_t generation_ = 0;
    };

    // Runs `replace` alone, once no Use is held, unless the stage of `seen` (a Use's generation) was replaced
    // already. Called without a Use held.
    template <class Replace>
    Result<void> replace(std::uint64_t seen, Replace&& replace) {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [this] { return !replacing_; });
        if (generation_ != seen) {
            return {};
        }
        replacing_ = true;
        changed_.wait(lock, [this] { return users_ == 0; });
        lock.unlock();
        Result<void> done = replace();
        lock.lock();
        ++generation_;
        replacing_ = false;
        lock.unlock();
        changed_.notify_all();
        return done;
    }

    std::uint64_t replacements() const {
        std::lock_guard lock(mutex_);
        return generation_;
    }

private:
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    std::uint64_t users_ = 0;
    std::uint64_t generation_ = 0;
    bool replacing_ = false;
};

} // namespace vkface::live
