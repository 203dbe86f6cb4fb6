// Command buffers recorded once and submitted many times: the way a network runs frame after frame. Owns
// its pool, its descriptor sets and a fence. One submission at a time; submitAndWait() waits for it.
#pragma once

#include "engine/profiler.hpp"
#include "engine/recorder.hpp"

#include <functional>
#include <memory>

namespace vkface {

class RecordedCommands {
public:
    static Result<RecordedCommands> create(DeviceContext& device, std::string_view name, std::size_t count = 1);
    RecordedCommands() = default;
    RecordedCommands(RecordedCommands&&) noexcept = default;
    RecordedCommands& operator=(RecordedCommands&&) noexcept = default;
    ~RecordedCommands();

    // Records command buffer `i` with `body`; with a profiler, its timestamps go to `slot`.
    Result<void> record(std::size_t i, const std::function<Result<void>(Recorder&)>& body, Profiler* profiler = nullptr,
                        std::uint32_t slot = 0);
    Result<void> submitAndWait(std::size_t i);
    std::size_t count() const { return commands_.size(); }
    bool recorded(std::size_t i) const { return recorded_[i]; }

private:
    DeviceContext* device_ = nullptr;
    std::string name_;
    std::unique_ptr<DescriptorArena> descriptors_;
    std::vector<VkCommandBuffer> commands_;
    std::vector<bool> recorded_;
    UniqueFence fence_;
    bool pending_ = false;   // a submission whose fence was not yet waited for
    UniqueCommandPool pool_; // destroyed first: it frees the command buffers
};

} // namespace vkface
