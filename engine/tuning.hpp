// Work splits (tilings) measured on the device in use. The ops choose theirs by rules measured on lavapipe
// (conv2dTiling, fullyConnectedTiling); a device whose costs differ (a GPU wants more, smaller invocations)
// gets its own by tuning: each layer's shapes are run alone with candidate tilings, every candidate's output
// checked against the rule's (tuneLayer), and the fastest confirmed inside the whole workload (confirmInPlace).
// `vkface bench --tune` tunes a network's layers and caches them per device (tunings-<device key>.json in the
// cache folder, beside the roofline), with the kernels' build: a cache made by other kernels is not used.
// Networks take them through NetworkOptions::tunings.
#pragma once

#include "engine/ops/conv2d.hpp"
#include "engine/ops/fully_connected.hpp"

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <variant>

namespace vkface {

// A layer as a network runs it: a convolution of `instances` inputs in one dispatch (sibling towers) at
// `batch`, or a fully connected layer (its config holds the batch).
struct TunableLayer {
    std::string name;
    std::variant<ops::Conv2dConfig, ops::FullyConnectedConfig> config;
    std::uint32_t instances = 1;
    std::uint32_t batch = 1;
};
// What a tiling is looked up by: every shape and option that reaches the kernel.
std::string tuningKey(const TunableLayer& layer);

struct TunedEntry {
    std::variant<ops::Conv2dTiling, ops::FullyConnectedTiling> tiling;
    double microseconds = 0;     // the tuned tiling's median: alone, or in place once confirmInPlace judged it
    double ruleMicroseconds = 0; // the rule's, measured the same way
};

struct Tunings {
    std::map<std::string, TunedEntry> entries; // by tuningKey
    // The tiling tuned for these shapes, or none.
    std::optional<ops::Conv2dTiling> conv2d(const ops::Conv2dConfig& config, std::uint32_t instances,
                                            std::uint32_t batch) const;
    std::optional<ops::FullyConnectedTiling> fullyConnected(const ops::FullyConnectedConfig& config) const;
};

// A fingerprint of the tunable kernels' SPIR-V: tilings measured with other kernels are not reused.
std::string tunedKernelsVersion();
// tunings-<device key>.json in the device's cache folder; empty when caching is off.
std::filesystem::path tuningsPath(const DeviceContext& device);
// The device's cached tunings: none when there is no cache (or it is off) or it was made by other kernels;
// an error that names the file when it cannot be read or is damaged.
Result<std::optional<Tunings>> loadTunings(const DeviceContext& device);
Result<std::optional<Tunings>> loadTunings(const DeviceContext& device, const std::filesystem::path& path);
// Writes the tunings (merged over what the file holds for other layers is the caller's choice), atomically:
// a failed write leaves the old file.
Result<void> saveTunings(const DeviceContext& device, const Tunings& tunings, const std::filesystem::path& path);

struct TuningOptions {
    std::uint32_t runs = 15;  // timed runs per candidate (the median counts), after one checked run
    double minGain = 0.03;    // a candidate must beat the best so far by this fraction
    std::uint32_t passes = 2; // rounds over the tiling's parameters
    std::uint32_t seed = 1;   // of the random weights and inputs
    std::function<void(const std::string&)> progress; // one line per candidate, when set
};

struct LayerTuning {
    std::string name;
    std::string key;
    TunedEntry entry;
    std::variant<ops::Conv2dTiling, ops::FullyConnectedTiling> rule; // the ops' own choice
    std::string ruleTiling, tunedTiling;                             // described for people
    std::uint32_t candidates = 0;                                    // tilings timed
    std::uint32_t rejected = 0; // tilings the op refused or whose outputs differed from the rule's
};
// Times the layer alone with the rule's tiling and with candidates varied from it one parameter at a time
// (coordinate descent), each output checked against the rule's; the fastest is kept.
Result<LayerTuning> tuneLayer(DeviceContext& device, const TunableLayer& layer, const TuningOptions& options);

// A layer's time inside a whole workload differs from its time alone (on lavapipe a small layer's unrolled
// code was faster alone and 1.6x slower after the layers before it), so tunings are confirmed in place: the
// workload built with the rules and built with every tuned tiling, timed in turns. A layer keeps its tuned
// tiling only where its own rows (its dispatches, by name: "<name>", "<name> (sum)", ...) ran faster in
// kConfirmWins of kConfirmRounds rounds and by the margin on the medians; the others go back to the rule.
using LayerTimes = std::map<std::string, double>; // a profiled run's rows: label -> median microseconds
// Times the workload built with the rules (false) or with the tunings (true).
using TimeWorkload = std::function<Result<LayerTimes>(bool tuned)>;
struct InPlaceCheck {
    std::string name;
    double ruleUs = 0, tunedUs = 0; // medians over the rounds of the layer's rows, summed
    std::uint32_t wins = 0, rounds = 0;
    bool kept = false;
};
// `results` are the layers' tunings (tuneLayer); `layers` every layer of the workload (a key may serve
// several). Results whose tiling is the rule's are not checked. Those not kept get the rule's tiling.
Result<std::vector<InPlaceCheck>> confirmInPlace(std::vector<LayerTuning>& results,
                                                 const std::vector<TunableLayer>& layers, const TimeWorkload& time,
                                                 const TuningOptions& options);

std::string describe(const ops::Conv2dTiling& t);
std::string describe(const ops::FullyConnectedTiling& t);

} // namespace vkface
