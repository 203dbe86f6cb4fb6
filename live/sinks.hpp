// Where the weights go: sinks, each run on its own thread behind a bounded queue that drops (sink_queue.hpp),
// so inference never waits on the disk or the network. A sink that sends the weights off the machine says so
// (sends()), and its writes are where the end-to-end latency is measured: from the arrival of the frame that
// made a record (weight_output.hpp) to its weights being sent.
#pragma once

#include "live/weights.hpp"

#include <filesystem>
#include <memory>
#include <string>

namespace vkface::live {

class WeightSink {
public:
    virtual ~WeightSink() = default;
    virtual std::string name() const = 0;
    virtual Result<void> write(const WeightRecord& record) = 0;
    // After the last write; a file sink puts its file in place here.
    virtual Result<void> finish() { return {}; }
    virtual bool sends() const { return false; }
};

// The weights CSV in the labels format (weights.hpp): a row per instant, the last record of each time.
Result<std::unique_ptr<WeightSink>> csvSink(const std::filesystem::path& path);

} // namespace vkface::live
