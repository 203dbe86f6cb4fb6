// The network outputs of `vkface run`, through stream/: OSC in the Babble form (VRCFaceTracking's Babble
// module, port 8888) and the VRChat form (/avatar/parameters/v2/..., port 9000), and the raw UDP packet that
// `vkface view --listen` renders; and the output shaping (range remap, One Euro smoothing) as the pipeline's
// OutputFilter. Sending never blocks, and where nobody listens it is harmless.
#pragma once

#include "live/pipeline.hpp"

#include <optional>
#include <string>

namespace vkface::live {

struct StreamOutputs {
    std::optional<std::string> babble; // "[ADDR:]PORT", empty text: 127.0.0.1:8888
    std::optional<std::string> vrchat; // likewise, 127.0.0.1:9000
    std::optional<std::string> udp;    // the raw packet; likewise, 127.0.0.1:9870
    std::string oscMapping;            // a JSON file changing the OSC forms' addresses (stream/osc_mapping.hpp)
};

Result<void> addStreamSinks(const StreamOutputs& outputs, std::vector<std::unique_ptr<WeightSink>>& sinks);

struct ShapingSpec {
    std::string remapFile;  // empty: no remap
    double minCutoff = 1.0; // One Euro parameters, used while smoothing is on
    double beta = 0.5;
};

// The remap (when given) then, while the controls have smoothing on, One Euro smoothing of each weight.
Result<OutputFilter> outputFilter(const ShapingSpec& spec);

} // namespace vkface::live
