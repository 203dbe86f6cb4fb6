// The paper's full model on the device: camera frames in, the rig's 57 weights out (Section 5, Eq. 6).
// The mouth and eye frames are copied up, preprocessed at both scales into rings of the last k+1 frames, the
// mouth expression network reads I^t and I^(t-k) from its ring, the neutral network reads I^t, the eye network
// reads its own ring, and the gate writes sigmoid(alpha (psi_N + beta)) * psi_E into weights 0..49 while the
// eye network writes 50..56 directly. psi_N is the logit that the mouth is expressive, so a neutral face damps
// the mouth weights towards 0.
//
// Two steps, one per camera, each its own submission, so that each camera runs on its own clock: the mouth
// step (upload, preprocessing, ring, expression and neutral networks, gate: weights 0..49) and the eye step
// (upload, preprocessing, ring, eye network: weights 50..56). step() runs both in one submission (the three
// networks layer by layer, one barrier a layer), the way a frame of both cameras is cheapest.
//
// With shared tower weights (NetworkConfig::sharedTowers), the rings hold tower outputs instead of frames:
// each frame's towers run once, and k frames later the head reads them again.
//
// The wearer's rest reference (a neutral network with NetworkConfig::rest; face/rest_reference.hpp has the
// rule): the model keeps the running reference at both of the mouth's preprocessed scales on the device, and
// the mouth step runs the rule around the networks (engine/ops/rest_reference.hpp): after the preprocessing,
// "start" copies this frame's reference into the neutral network's rest.* inputs (the frame itself on a
// history's first frame, resetHistory(Mouth), or after FaceModelOptions::rest.restartAfter frames that moved
// nothing); the neutral network reads frame t and them; after the networks, "move" sets the running reference
// from them, moved toward the frame by rate if the logit called it neutral. The host sets the restart in a
// small buffer before each mouth submission and reads the logit after it (RestReferenceState), so the commands
// are recorded once. Without a rest network the model has none of it (no dispatch, no memory).
//
// Each camera's history starts at its first frame, which fills every slot of its ring, so frames 0..k-1 see
// I^0 as their I^(t-k); resetHistory() starts it again (after a camera gap, whose frames before it are stale).
//
// The eye apart (FaceModelOptions::eyeDevice): the eye's step (its upload, preprocessing, ring, network and
// readback) is made on, and submitted to, a device context of its own (DeviceContext::openSecondPath: a second
// queue, or a second device), so that it never waits behind the mouth's step or the renderer's submissions on
// the first. Its network then writes its own 7-weight tensor (eyeNetworkOutput()), which goes to the host
// inside its step as always (eyeOutput()); the next mouth step copies the latest of them from the host into
// weights 50..56 of the weight buffer that the renderer reads. So with the eye apart, weights() and
// mouthOutput() hold the eye's part as of the latest mouth step, and step() runs the eye's step, then the
// mouth's.
//
// Thread safety: the mouth calls (setMouthFrame, stepMouth, readWeights, readExpression, readLogit, setGate,
// setRest, readRestReference) and the eye calls (setEyeFrame, stepEye) may run on two threads at once: each
// camera's step has its own upload buffer, command buffers and fence, and the device's queue lock serialises
// their submissions (with the eye apart, its weights pass between the two under a lock of their own). Within
// each, and for everything else, one thread at a time.
#pragma once

#include "engine/network.hpp"
#include "engine/ops/activation.hpp"
#include "engine/ops/gate.hpp"
#include "engine/ops/preprocess.hpp"
#include "engine/ops/rest_reference.hpp"
#include "engine/recorded_commands.hpp"
#include "face/networks.hpp"
#include "face/rest_reference.hpp"
#include "face/tensor_ring.hpp"

#include <array>
#include <map>
#include <memory>
#include <mutex>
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
    // The wearer's rest reference's rule, for a neutral network with config.rest (see above).
    RestReferenceOptions rest;
    CameraInput mouth{{ops::PixelFormat::Rgb8, 640, 480, 0, 0}, {}, {}, true};
    CameraInput eye{{ops::PixelFormat::Gray8, 320, 240, 0, 0}, {}, {}, true};
    // The eye's step on this context instead of the model's (see "The eye apart" above); it must outlive the
    // model. Null: the model's device, the eye's network writing the weight buffer directly.
    DeviceContext* eyeDevice = nullptr;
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
    std::uint64_t rest = 0;   // the wearer's rest reference and its controls (a neutral network with config.rest)
    std::uint64_t total() const { return networks.total() + rings + frames + rest; }
};

class FaceModel {
public:
    static Result<std::unique_ptr<FaceModel>> create(DeviceContext& device, FaceNetworks networks,
                                                     const FaceModelOptions& options);
    FaceModel(const FaceModel&) = delete;
    FaceModel& operator=(const FaceModel&) = delete;
    ~FaceModel();

    enum class Camera { Mouth, Eye };

    // Copies one frame of each camera (laid out as the options said) for the next step().
    Result<void> setFrames(std::span<const std::uint8_t> mouth, std::span<const std::uint8_t> eye);
    // Runs one frame of both cameras and waits for it: one submission when both histories are at the same
    // frame (as when only step() is used), else the two steps one after the other.
    Result<void> step();
    // One camera's frame for its next step, and the step (waited for).
    Result<void> setMouthFrame(std::span<const std::uint8_t> mouth);
    Result<void> setEyeFrame(std::span<const std::uint8_t> eye);
    Result<void> stepMouth();
    Result<void> stepEye();
    // The camera's next step starts its history afresh, as its first frame did: every ring slot gets that
    // frame, so no frame from before is taken as I^(t-k); for the mouth, the rest reference restarts from it too.
    void resetHistory(Camera camera);
    // Records frame `frame`'s work (as step() runs it) into a recorder, e.g. one with a profiler attached.
    Result<void> recordFrame(Recorder& recorder, std::uint64_t frame) const;

    // The 57 weights of the latest frame, in rig order; the renderer binds this view.
    TensorView weights() const { return weights_.view(); }
    Result<std::vector<float>> readWeights() const { return weights_.download(); }
    // The 57 weights and the neutral logit as the latest mouth step left them (the eye's part as of then),
    // copied to host memory inside that step's own submission: no submission to wait for behind the other
    // camera's or the renderer's. For the mouth's thread, after its step.
    struct MouthOutput {
        std::vector<float> weights;
        float logit = 0;
    };
    MouthOutput mouthOutput() const;
    // The eye network's 7 weights (rig shapes 50..56) as the latest eye step left them, copied to host memory
    // inside that step's submission likewise. For the eye's thread, after its step.
    std::array<float, 7> eyeOutput() const;
    // The ungated mouth expression weights and the neutral logit of the latest frame.
    Result<std::vector<float>> readExpression() const { return expression_.download(); }
    Result<float> readLogit() const;
    // The preprocessed inputs network `kind` read for the latest frame, by input name (for checking the model
    // against another implementation); with a rest neutral network, its rest.* too. Not available with shared towers,
    // where the rings hold features.
    Result<std::map<std::string, std::vector<float>>> readNetworkInputs(NetworkKind kind) const;

    // The wearer's rest reference (rest.large, rest.small) as the latest mouth step left it, after its move (what
    // the neutral network read is in readNetworkInputs(Neutral)). An error without a rest network or before the
    // first mouth step.
    Result<std::map<std::string, std::vector<float>>> readRestReference() const;
    bool usesRestReference() const { return rest_ != nullptr; }

    Result<void> setGate(ops::GateControls controls) { return gate_.setControls(controls); }
    // The rest reference's rule from the next mouth step on (for the mouth's thread, between its steps).
    Result<void> setRest(const RestReferenceOptions& options);
    std::uint64_t framesRun() const { return mouthRun_; } // mouth steps, by step() or stepMouth()
    std::uint64_t eyeFramesRun() const { return eyeRun_; }
    std::uint32_t frameOffset() const { return config_.frameOffset; }
    bool sharedTowers() const { return config_.sharedTowers; }
    FaceModelMemory memory() const;
    // Every network the model runs, in the order a frame runs them.
    std::vector<const Network*> networks() const;
    // Whether the eye's step runs on a context of its own.
    bool eyeApart() const { return eyeDevice_ != device_; }

private:
    FaceModel() = default;
    struct CameraState; // one camera's upload, preprocessing, history and networks
    struct Rest;        // the wearer's rest reference, with a rest neutral network
    Result<void> setUp(FaceNetworks networks, bool rest);
    Result<void> setUpRest(const graph::Graph& neutral);
    Result<void> readRestInputs(std::map<std::string, std::vector<float>>& inputs) const; // rest.*, as read
    std::uint64_t restMemory() const;
    // The mouth's preprocessed frame t at one scale, as the networks read it.
    TensorView mouthFrameView(std::uint64_t t, bool large) const;
    // Around each mouth submission: the rest reference's restart for it, and the rule's state after it.
    Result<bool> beforeMouthStep();
    void afterMouthStep(bool restarted);
    Result<void> setFrame(CameraState& c, std::span<const std::uint8_t> bytes);
    void recordUpload(Recorder& r, const CameraState& c) const;
    // The preprocessing of camera c's frame into ring slot `slot` (with shared towers, into its inputs).
    void preprocessJobs(const CameraState& c, std::uint64_t slot, std::vector<ops::Preprocess::Job>& jobs) const;
    // With shared towers, records camera c's towers; the bindings of its network (recorded with the others).
    Result<std::vector<NetworkBinding>> networkBindings(Recorder& r, const CameraState& c, std::uint64_t frame) const;
    // Records the mouth's work at its history's frame `mouthFrame` (when set) and the eye's at `eyeFrame`.
    Result<void> recordSteps(Recorder& r, std::optional<std::uint64_t> mouthFrame,
                             std::optional<std::uint64_t> eyeFrame) const;
    // The command buffers of one kind of step (both cameras, mouth, eye), recorded unless they are, and the
    // one for history frame t.
    Result<void> ensureCommands(std::unique_ptr<RecordedCommands>& commands, const char* name, bool mouth, bool eye);
    std::size_t commandIndex(std::uint64_t t) const;
    // What the eye network writes in the eye's step, and the eye's readback copies: weights 50..56 of the weight
    // buffer, or with the eye apart its own tensor on its context.
    TensorView eyeNetworkOutput() const;

    DeviceContext* device_ = nullptr;
    DeviceContext* eyeDevice_ = nullptr; // device_ unless the eye is apart
    FaceModelOptions options_;
    NetworkConfig config_;
    std::unique_ptr<CameraState> mouth_;
    std::unique_ptr<CameraState> eye_;
    std::unique_ptr<Network> neutral_;
    std::unique_ptr<Rest> rest_; // null unless the neutral network takes the rest reference
    ops::Gate gate_;             // the mouth's weights, gated and clamped to [0, 1]
    ops::Activation eyeRange_;   // the eye's weights clamped to [0, 1] in place
    Tensor expression_;
    Tensor logit_;
    Tensor weights_;
    Buffer mouthOutput_; // host-readable: the weights, then the logit, copied at the end of each mouth step
    Buffer eyeOutput_;   // host-readable: weights 50..56, copied at the end of each eye step (on the eye's context)
    // The eye apart: its latest weights, from the eye's thread to the mouth's, and the mouth step's upload of
    // them into the weight buffer.
    mutable std::mutex eyeMutex_;
    std::array<float, 7> latestEye_{};
    Buffer eyeToWeights_;
    // Frames into each camera's history (since its first frame or its last reset), and steps run.
    std::uint64_t mouthFrame_ = 0, eyeFrame_ = 0;
    std::uint64_t mouthRun_ = 0, eyeRun_ = 0;

    // Per kind of step, one command buffer per ring phase plus one for a history's first frame; recorded on
    // the first such step (which takes long on lavapipe: run each step once before the camera threads do, so
    // that two threads do not record at once and no frame's latency pays for it).
    std::unique_ptr<RecordedCommands> bothCommands_, mouthCommands_, eyeCommands_;
};

} // namespace vkface::face
