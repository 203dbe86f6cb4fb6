// The evaluation of trained face networks on a dataset's frames (issue 22; the paper's Section 6): each
// network runs on the engine, batched, on the inputs the trainer trains on (frame_inputs.hpp), and its outputs
// are compared with the labels.
//
// Reported, per network present:
//   - mouth and eye expression networks: mean absolute error per shape and per rig group (rig.hpp: speech,
//     tongue, FACS mouth, eye), over all evaluated frames, and how many predicted weights fall outside [0, 1];
//   - neutral network: accuracy of "expressive" (logit > 0) against the labels (neutral < 0.5 is expressive,
//     as synth labels a frame whose lower-face weights are all below Performance::kNeutralThreshold neutral);
//   - mouth and neutral together: the gated weights sigmoid(alpha (logit + beta)) * expression (Eq. 6, by
//     ops::Gate on the device), their error on neutral frames and on expressive frames, with and without the
//     gate (the paper's Figure 14).
// The per-frame predictions are kept for the figures (figures.hpp).
#pragma once

#include "engine/graph.hpp"
#include "engine/ops/gate.hpp"
#include "face/networks.hpp"
#include "face/rest_reference.hpp"
#include "rig/rig.hpp"
#include "synth/dataset.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::train {

// Which frames: those of held-out identities (the default), of training identities, or all.
enum class EvalSplit { HeldOut, Training, All };
const char* evalSplitName(EvalSplit split); // "held-out", "training", "all"
Result<EvalSplit> evalSplitByName(std::string_view name);

struct LoadedNetwork {
    face::NetworkKind kind;
    face::NetworkConfig config;
    bool twoFrames = false; // reads frame t-k too (an expression network with the inputs frame_tk.*)
    graph::Graph graph;
    std::string file; // where it came from, for messages
};

// The networks to evaluate: a folder with mouth.onnx, neutral.onnx and eye.onnx (each checked to be of its
// kind, as live/models.hpp reads them), or one ONNX file of any one network. Each is checked to carry its kind
// and configuration and to have the inputs and output of that kind and configuration; errors name the file.
struct ModelSet {
    std::string source;
    std::vector<LoadedNetwork> networks;
    const LoadedNetwork* find(face::NetworkKind kind) const;
};
// With `only`, a folder needs (and gives) just those networks' files.
Result<ModelSet> loadModels(const std::filesystem::path& path, std::span<const face::NetworkKind> only = {});
// The same checks for a graph in memory (`file` names it in messages).
Result<LoadedNetwork> checkNetwork(graph::Graph graph, std::string file);

struct EvaluationOptions {
    EvalSplit split = EvalSplit::HeldOut;
    std::uint32_t batch = 16;
    std::uint64_t maxFrames = 0;     // per camera, evenly spaced through the split's frames; 0: all of them
    ops::GateControls gate;          // the paper's alpha = 1, beta = 0
    face::RestReferenceOptions rest; // a neutral network with the rest reference: the live model's rule
    Precision precision = Precision::Fp32;
    // Called once the frames are chosen (with 0 done), then after each batch, with the total of all cameras.
    std::function<void(std::uint64_t done, std::uint64_t total)> progress;
};

struct ShapeError {
    std::string name;
    rig::Group group;
    double mae = 0;
    double maxError = 0;
    std::optional<double> gatedMae; // mouth shapes, where the neutral network is there too
};

struct GroupError {
    rig::Group group;
    std::size_t shapes = 0;
    double mae = 0;        // over the group's shapes and the frames
    double maeClamped = 0; // of the outputs clamped to [0, 1], as the rig takes them (vkface train's figure)
    double atRest = 0;     // of answering 0 for every weight (their median): what a model must beat on MAE
    std::optional<double> gatedMae;
};

// Predicted values outside [0, 1].
struct RangeCount {
    std::uint64_t values = 0;
    std::uint64_t outside = 0;
    double min = 0, max = 0;
    bool allInside() const { return outside == 0; }
    double share() const { return values ? static_cast<double>(outside) / static_cast<double>(values) : 0; }
};

// The error on the frames of one kind of script segment (synth::Dataset::segmentOf: "sentence",
// "expression", ...): Table 1 compares networks on speech and on expressions.
struct SegmentError {
    std::uint64_t frames = 0;
    double maeClamped = 0;
    double atRest = 0;
};

struct ExpressionReport {
    face::NetworkKind kind;
    std::string file;
    std::uint64_t frames = 0;
    std::vector<ShapeError> shapes; // the network's outputs, in rig order
    std::vector<GroupError> groups; // the groups that have shapes here, in rig order
    double mae = 0;                 // over all shapes and frames
    double maeClamped = 0;          // the same with the outputs clamped to [0, 1]
    double atRest = 0;              // the error of answering 0 for every weight, on the same frames
    // 1 - (squared error of the clamped outputs) / (squared deviation of the labels from their mean), pooled
    // over the shapes: the share of the weights' variance the network explains. 0 is a constant answer (the
    // labels' mean), 1 perfect tracking; unlike the MAE it is not won by answering 0 to sparse weights.
    double explained = 0;
    std::map<std::string, SegmentError> segments; // by the kind of segment the frames lie in
    RangeCount range;
};

struct NeutralReport {
    std::string file;
    std::uint64_t frames = 0;
    std::uint64_t expressiveFrames = 0; // labelled expressive
    std::uint64_t truePositives = 0;    // labelled expressive, predicted expressive
    std::uint64_t trueNegatives = 0;    // labelled neutral, predicted neutral
    // Expressive frames by the strength of their strongest lower-face weight (bands kStrengthBands), and how many
    // of each were recognised: a faint expression barely changes the image, so misses concentrate in the first.
    static constexpr std::array<float, 5> kStrengthBands{0.05f, 0.1f, 0.2f, 0.4f, 1.01f};
    std::array<std::uint64_t, kStrengthBands.size() - 1> bandFrames{};
    std::array<std::uint64_t, kStrengthBands.size() - 1> bandRecognised{};
    double accuracy() const {
        return frames ? static_cast<double>(truePositives + trueNegatives) / static_cast<double>(frames) : 0;
    }
};

// Mean absolute error of the 50 mouth weights on the frames of one kind, with and without the gate.
struct GatedError {
    std::uint64_t frames = 0;
    double ungated = 0;
    double gated = 0;
};

struct GateReport {
    ops::GateControls controls;
    GatedError neutralFrames;
    GatedError expressiveFrames;
    GatedError allFrames;
    RangeCount range; // of the gated weights
};

// One camera's frames and what the networks said of them, row-major per frame.
struct CameraPredictions {
    std::vector<std::uint64_t> frames; // dataset frame indices
    std::vector<float> expression;     // frames x outputs (mouth: 50, eye: 7), as the network gave them
    std::vector<float> gated;          // mouth: frames x 50 through the gate, where the neutral network ran
    std::vector<float> logits;         // mouth: the neutral network's logit per frame
    std::uint32_t outputs = 0;         // 50 or 7, 0 where no expression network ran
    std::uint32_t firstShape = 0;      // the rig index of output 0
};

struct Evaluation {
    std::string model;
    std::string dataset;
    EvalSplit split = EvalSplit::HeldOut;
    std::optional<ExpressionReport> mouth;
    std::optional<ExpressionReport> eye;
    std::optional<NeutralReport> neutral;
    std::optional<GateReport> gate;
    CameraPredictions mouthFrames;
    CameraPredictions eyeFrames;

    // Whether every predicted weight (the expression networks', and the gated ones) is in [0, 1].
    bool weightsInRange() const;
};

// Runs every network of `models` on the dataset's frames of the split. Refuses a dataset without the camera a
// network needs, and a split with no frames, naming the dataset.
Result<Evaluation> evaluate(DeviceContext& device, const ModelSet& models, const synth::Dataset& dataset,
                            const std::filesystem::path& datasetPath, const EvaluationOptions& options);

// Everything above but the per-frame predictions, for the ablation table and regression tests.
nlohmann::json toJson(const Evaluation& evaluation);
// The same as a readable table.
std::string formatReport(const Evaluation& evaluation);

} // namespace vkface::train
