// The paper's full model on the device: camera frames in, the rig's 57 weights out (Section 5, Eq. 6).
// Per frame, in one submission: the mouth and eye frames are copied up, preprocessed at both scales into
// rings of the last k+1 frames, the mouth expression network reads I^t and I^(t-k) from its ring, the
// neutral network reads I^t, the eye network reads its own ring, and the gate writes
// sigmoid(alpha (psi_N + beta)) * psi_E into weights 0..49 while the eye network writes 50..56 directly. psi_N is
// the logit that the mouth is expressive, so a neutral face damps the mouth weights towards 0.
//
// With shared tower weights (NetworkConfig::sharedTowers), the rings hold tower outputs instead of frames:
// each frame's towers run once, and k frames later the head reads them again.
//
// The first frame fills every slot of the rings, so frames 0..k-1 see I^0 as their I^(t-k).
// One thread at a time; runs do not overlap.
#pragma once

#include "engine/network.hpp"
#include "engine/ops/gate.hpp"
#include "engine/ops/preprocess.hpp"
#include "engine/recorded_commands.hpp"
#include "face/networks.hpp"
#include "face/tensor_ring.hpp"

#include <map>
#include <memory>
#include <optional>

namespace vkface::face {

struct CameraInput {
    ops::FrameLayout layout;
    ops::Crop crop;                   // the part of the frame the network sees; default the whole frame
    ops::Normalization normalization; // default: value / 255
    bool antialias = true;
};

struct FaceModelOptions {
    Precision precision = Precision::Fp32;
    // Tilings tuned on this device (engine/tuning.hpp), for the networks' layers they were tuned for; read
    // while the model is created.
    const Tunings* tunings = nullptr;
    ops::GateControls gate; // the paper's alpha = 1, beta = 0
    CameraInput mouth{{ops::PixelFormat::Rgb8, 640, 480, 0, 0}, {}, {}, true};
    CameraInput eye{{ops::PixelFormat::Gray8, 320, 240, 0, 0}, {}, {}, true};
};

struct FaceNetworks {
    graph::Graph mouth;   // NetworkKind::MouthExpression
    graph::Graph neutral; // NetworkKind::Neutral
    graph::Graph eye;     // NetworkKind::EyeExpression
};
Result<FaceNetworks> buildFaceNetworks(const NetworkConfig& config, std::uint32_t seed);

struct FaceModelMemory {
    NetworkMemory networks;
    std::uint64_t rings = 0;  // frame or feature history
    std::uint64_t frames = 0; // upload and frame buffers, gate and outputs
    std::uint64_t total() const { return networks.total() + rings + frames; }
};

class FaceModel {
public:
    static Result<std::unique_ptr<FaceModel>> create(DeviceContext& device, FaceNetworks networks,
                                                     const FaceModelOptions& options);
    FaceModel(const FaceModel&) = delete;
    FaceModel& operator=(const FaceModel&) = delete;
    ~FaceModel();

    // Copies one frame of each camera (laid out as the options said) for the next step().
    Result<void> setFrames(std::span<const std::uint8_t> mouth, std::span<const std::uint8_t> eye);
    // Runs one frame and waits for it.
    Result<void> step();
    // Records frame `frame`'s work (as step() runs it) into a recorder, e.g. one with a profiler attached.
    Result<void> recordFrame(Recorder& recorder, std::uint64_t frame) const;

    // The 57 weights of the latest frame, in rig order; the renderer binds this view.
    TensorView weights() const { return weights_.view(); }
    Result<std::vector<float>> readWeights() const { return weights_.download(); }
    // The ungated mouth expression weights and the neutral logit of the latest frame.
    Result<std::vector<float>> readExpression() const { return expression_.download(); }
    Result<float> readLogit() const;
    // The preprocessed inputs network `kind` read for the latest frame, by input name (for checking the model
    // against another implementation). Not available with shared towers, where the rings hold features.
    Result<std::map<std::string, std::vector<float>>> readNetworkInputs(NetworkKind kind) const;

    Result<void> setGate(ops::GateControls controls) { return gate_.setControls(controls); }
    std::uint64_t framesRun() const { return frame_; }
    std::uint32_t frameOffset() const { return config_.frameOffset; }
    bool sharedTowers() const { return config_.sharedTowers; }
    FaceModelMemory memory() const;
    // Every network the model runs, in the order a frame runs them.
    std::vector<const Network*> networks() const;

private:
    FaceModel() = default;
    struct Camera; // one camera's upload, preprocessing, history and networks
    Result<void> setUp(FaceNetworks networks);
    void recordUpload(Recorder& r, const Camera& c) const;
    // The preprocessing of camera c's frame into ring slot `slot` (with shared towers, into its inputs).
    void preprocessJobs(const Camera& c, std::uint64_t slot, std::vector<ops::Preprocess::Job>& jobs) const;
    // With shared towers, records camera c's towers; the bindings of its network (recorded with the others).
    Result<std::vector<NetworkBinding>> networkBindings(Recorder& r, const Camera& c, std::uint64_t frame) const;

    DeviceContext* device_ = nullptr;
    FaceModelOptions options_;
    NetworkConfig config_;
    std::unique_ptr<Camera> mouth_;
    std::unique_ptr<Camera> eye_;
    std::unique_ptr<Network> neutral_;
    ops::Gate gate_;
    Tensor expression_;
    Tensor logit_;
    Tensor weights_;
    std::uint64_t frame_ = 0;

    // One command buffer per ring phase, plus one for the first frame; recorded on the first step().
    std::unique_ptr<RecordedCommands> commands_;
};

} // namespace vkface::face
