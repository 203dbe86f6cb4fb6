#include "face/face_model.hpp"

#include "engine/subgraph.hpp"
#include "face/face_model_rest.hpp"

#include <cstring>
#include <fmt/format.h>

namespace vkface::face {

struct FaceModel::CameraState {
    std::string name;
    DeviceContext* device = nullptr; // where this camera's step runs
    CameraInput input;
    Buffer staging;
    Buffer frame;
    ops::Preprocess large, small;
    // Without shared towers the rings hold preprocessed frames; with them, tower outputs.
    std::optional<TensorRing> largeRing, smallRing;
    Tensor largeInput, smallInput;   // shared towers: this frame, preprocessed
    std::unique_ptr<Network> towers; // shared towers: frame_t.* -> frame_t.*.features
    std::unique_ptr<Network> net;    // the whole network, or (shared towers) the head on the features
    Tensor output;                   // the eye on a device of its own: its network's 7 weights
};

namespace {

constexpr VkPipelineStageFlags kAllWork = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;

// `camera` names the network's kernels in profiles, where the three networks' node names are the same.
Result<std::unique_ptr<Network>> compile(DeviceContext& device, graph::Graph g, const FaceModelOptions& model,
                                         const std::string& name, const std::string& camera) {
    NetworkOptions options;
    options.precision = model.precision;
    options.tunings = model.tunings;
    options.name = name;
    options.kernelPrefix = camera + ": ";
    return Network::create(device, std::move(g), options);
}

Result<void> expectKind(const graph::Graph& g, NetworkKind kind) {
    VKFACE_ASSIGN(NetworkKind actual, networkKind(g));
    if (actual != kind) {
        return makeError(fmt::format("the {} network slot was given a {} network", kindName(kind), kindName(actual)));
    }
    return {};
}

// Whether the neutral network takes the wearer's rest reference, as its configuration says (a model without one
// takes none), and never an input rest.* that nothing would bind.
Result<bool> takesRest(const graph::Graph& neutral) {
    bool rest = false;
    if (neutral.metadata.contains(graph::kMetaConfig)) {
        VKFACE_ASSIGN(const NetworkConfig config, networkConfig(neutral));
        rest = usesRest(NetworkKind::Neutral, config);
    }
    for (const graph::ValueInfo& in : neutral.inputs) {
        if (!rest && (in.name == restInput(true) || in.name == restInput(false))) {
            return makeError(fmt::format("the neutral network takes {} but its configuration says it takes no rest "
                                         "reference (rest off): its metadata does not match its graph",
                                         in.name));
        }
    }
    return rest;
}

} // namespace

Result<FaceNetworks> buildFaceNetworks(const NetworkConfig& config, std::uint32_t seed) {
    FaceNetworks n;
    VKFACE_ASSIGN(n.mouth, buildNetwork(NetworkKind::MouthExpression, config, seed));
    VKFACE_ASSIGN(n.neutral, buildNetwork(NetworkKind::Neutral, config, seed + 1));
    VKFACE_ASSIGN(n.eye, buildNetwork(NetworkKind::EyeExpression, config, seed + 2));
    return n;
}

FaceModel::~FaceModel() = default;

Result<std::unique_ptr<FaceModel>> FaceModel::create(DeviceContext& device, FaceNetworks networks,
                                                     const FaceModelOptions& options) {
    VKFACE_TRY(expectKind(networks.mouth, NetworkKind::MouthExpression));
    VKFACE_TRY(expectKind(networks.neutral, NetworkKind::Neutral));
    VKFACE_TRY(expectKind(networks.eye, NetworkKind::EyeExpression));
    std::unique_ptr<FaceModel> model(new FaceModel());
    model->device_ = &device;
    model->eyeDevice_ = options.eyeDevice ? options.eyeDevice : &device;
    model->options_ = options;
    model->options_.eyeDevice = nullptr; // eyeDevice_ says it
    VKFACE_ASSIGN(model->config_, networkConfig(networks.mouth));
    VKFACE_ASSIGN(const bool rest, takesRest(networks.neutral));
    VKFACE_TRY(model->setUp(std::move(networks), rest));
    model->options_.tunings = nullptr; // read by setUp() only; the caller's may not outlive the model
    return model;
}

Result<void> FaceModel::setUp(FaceNetworks networks, bool rest) {
    DeviceContext& device = *device_;
    const NetworkConfig& c = config_;
    const std::uint32_t slots = c.frameOffset + 1;
    if (rest) {
        VKFACE_TRY(setUpRest(networks.neutral));
    }

    auto makeCamera = [&](DeviceContext& on, const std::string& name, const CameraInput& input, graph::Graph g,
                          std::uint32_t channels) -> Result<std::unique_ptr<CameraState>> {
        auto cam = std::make_unique<CameraState>();
        cam->name = name;
        cam->device = &on;
        cam->input = input;
        const std::uint64_t bytes = (input.layout.byteOffset + input.layout.bytes() + 3) / 4 * 4;
        if (input.layout.width == 0 || input.layout.height == 0) {
            return makeError(fmt::format("the {} camera's frame size is empty", name));
        }
        VKFACE_ASSIGN(cam->staging, Buffer::create(on, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload,
                                                   name + " frame upload"));
        VKFACE_ASSIGN(cam->frame, Buffer::create(on, bytes, kStorageUsage, MemoryUse::Device, name + " frame"));
        ops::PreprocessConfig large{input.layout.format, c.largeWidth, c.largeHeight, channels, input.antialias};
        ops::PreprocessConfig small{input.layout.format, c.smallWidth, c.smallHeight, channels, input.antialias};
        // The crop is known now: both passes of each resize can run with their taps unrolled.
        const ops::Crop crop = ops::cropOf(input.layout, input.crop);
        large.rowTaps = ops::rowTapsFor(crop.width, c.largeWidth);
        small.rowTaps = ops::rowTapsFor(crop.width, c.smallWidth);
        large.columnTaps = ops::rowTapsFor(crop.height, c.largeHeight);
        small.columnTaps = ops::rowTapsFor(crop.height, c.smallHeight);
        VKFACE_ASSIGN(cam->large, ops::Preprocess::create(on, large, name + " preprocess large"));
        VKFACE_ASSIGN(cam->small, ops::Preprocess::create(on, small, name + " preprocess small"));
        VKFACE_TRY(cam->large.check(input.layout, input.crop, bytes));
        if (!c.sharedTowers) {
            VKFACE_ASSIGN(TensorRing lr,
                          TensorRing::create(on, cam->large.outputShape(), slots, name + " frames large"));
            VKFACE_ASSIGN(TensorRing sr,
                          TensorRing::create(on, cam->small.outputShape(), slots, name + " frames small"));
            cam->largeRing = std::move(lr);
            cam->smallRing = std::move(sr);
            VKFACE_ASSIGN(cam->net, compile(on, std::move(g), options_, name + " network", name));
            return cam;
        }
        const std::string out =
            networkOutput(name == "eye" ? NetworkKind::EyeExpression : NetworkKind::MouthExpression);
        VKFACE_ASSIGN(graph::Graph towers,
                      graph::extractSubgraph(g, {frameInput(false, true), frameInput(false, false)},
                                             {towerFeatures(false, true), towerFeatures(false, false)},
                                             name + " towers"));
        VKFACE_ASSIGN(graph::Graph head,
                      graph::extractSubgraph(g,
                                             {towerFeatures(false, true), towerFeatures(false, false),
                                              towerFeatures(true, true), towerFeatures(true, false)},
                                             {out}, name + " head"));
        VKFACE_ASSIGN(cam->towers, compile(on, std::move(towers), options_, name + " towers", name));
        VKFACE_ASSIGN(cam->net, compile(on, std::move(head), options_, name + " head", name));
        VKFACE_ASSIGN(cam->largeInput, Tensor::create(on, {cam->large.outputShape()}, name + " input large"));
        VKFACE_ASSIGN(cam->smallInput, Tensor::create(on, {cam->small.outputShape()}, name + " input small"));
        const Shape lf = cam->towers->output(0).shape(), sf = cam->towers->output(1).shape();
        VKFACE_ASSIGN(TensorRing lr, TensorRing::create(on, lf, slots, name + " features large"));
        VKFACE_ASSIGN(TensorRing sr, TensorRing::create(on, sf, slots, name + " features small"));
        cam->largeRing = std::move(lr);
        cam->smallRing = std::move(sr);
        return cam;
    };
    VKFACE_ASSIGN(mouth_, makeCamera(device, "mouth", options_.mouth, std::move(networks.mouth), 3));
    VKFACE_ASSIGN(eye_, makeCamera(*eyeDevice_, "eye", options_.eye, std::move(networks.eye), 1));
    VKFACE_ASSIGN(neutral_, compile(device, std::move(networks.neutral), options_, "neutral network", "neutral"));
    VKFACE_ASSIGN(gate_, ops::Gate::create(device, outputCount(NetworkKind::MouthExpression), "gate"));
    VKFACE_TRY(gate_.setControls(options_.gate));
    VKFACE_ASSIGN(eyeRange_, ops::Activation::create(*eyeDevice_, ops::ActivationKind::UnitRange,
                                                     outputCount(NetworkKind::EyeExpression), "eye weights range"));
    VKFACE_ASSIGN(expression_,
                  Tensor::create(device, {{1, outputCount(NetworkKind::MouthExpression), 1, 1}}, "mouth expression"));
    VKFACE_ASSIGN(logit_, Tensor::create(device, {{1, 1, 1, 1}}, "neutral logit"));
    VKFACE_ASSIGN(weights_, Tensor::create(device, {{1, 57, 1, 1}}, "face weights"));
    VKFACE_ASSIGN(mouthOutput_, Buffer::create(device, 58 * sizeof(float), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                               MemoryUse::Readback, "mouth step output"));
    VKFACE_ASSIGN(eyeOutput_, Buffer::create(*eyeDevice_, 7 * sizeof(float), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                             MemoryUse::Readback, "eye step output"));
    if (eyeApart()) {
        VKFACE_ASSIGN(eye_->output, Tensor::create(*eyeDevice_, {{1, 7, 1, 1}}, "eye network output"));
        VKFACE_ASSIGN(eyeToWeights_, Buffer::create(device, 7 * sizeof(float), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                                    MemoryUse::Upload, "eye weights to the face weights"));
        std::memset(eyeToWeights_.mapped(), 0, 7 * sizeof(float));
    }
    return {};
}

Result<void> FaceModel::setFrame(CameraState& cam, std::span<const std::uint8_t> bytes) {
    const ops::FrameLayout& l = cam.input.layout;
    const std::uint64_t needed = l.byteOffset + l.bytes();
    if (bytes.size() < needed) {
        return makeError(fmt::format("the {} frame has {} bytes; a {}x{} frame in its format needs {}", cam.name,
                                     bytes.size(), l.width, l.height, needed));
    }
    std::memcpy(cam.staging.mapped(), bytes.data(), std::min<std::uint64_t>(bytes.size(), cam.staging.size()));
    return {};
}

Result<void> FaceModel::setFrames(std::span<const std::uint8_t> mouth, std::span<const std::uint8_t> eye) {
    VKFACE_TRY(setFrame(*mouth_, mouth));
    return setFrame(*eye_, eye);
}

Result<void> FaceModel::setMouthFrame(std::span<const std::uint8_t> mouth) {
    return setFrame(*mouth_, mouth);
}

Result<void> FaceModel::setEyeFrame(std::span<const std::uint8_t> eye) {
    return setFrame(*eye_, eye);
}

void FaceModel::recordUpload(Recorder& r, const CameraState& cam) const {
    VkBufferCopy region{0, 0, cam.staging.size()};
    vkCmdCopyBuffer(r.commandBuffer(), cam.staging.handle(), cam.frame.handle(), 1, &region);
}

void FaceModel::preprocessJobs(const CameraState& cam, std::uint64_t slot,
                               std::vector<ops::Preprocess::Job>& jobs) const {
    const ops::FrameLayout& layout = cam.input.layout;
    const TensorView large = config_.sharedTowers ? cam.largeInput.view() : cam.largeRing->slot(slot);
    const TensorView small = config_.sharedTowers ? cam.smallInput.view() : cam.smallRing->slot(slot);
    jobs.push_back({&cam.large, cam.frame.handle(), layout, cam.input.crop, cam.input.normalization, large,
                    cam.frame.allocatedSize()});
    jobs.push_back({&cam.small, cam.frame.handle(), layout, cam.input.crop, cam.input.normalization, small,
                    cam.frame.allocatedSize()});
}

TensorView FaceModel::mouthFrameView(std::uint64_t t, bool large) const {
    if (config_.sharedTowers) {
        return large ? mouth_->largeInput.view() : mouth_->smallInput.view();
    }
    return large ? mouth_->largeRing->slot(t) : mouth_->smallRing->slot(t);
}

Result<std::vector<NetworkBinding>> FaceModel::networkBindings(Recorder& r, const CameraState& cam,
                                                               std::uint64_t frame) const {
    const std::uint32_t slots = config_.frameOffset + 1;
    const bool first = frame == 0;
    std::vector<NetworkBinding> inputs;
    if (!config_.sharedTowers) {
        inputs = {{frameInput(false, true), cam.largeRing->slot(frame)},
                  {frameInput(false, false), cam.smallRing->slot(frame)},
                  {frameInput(true, true), cam.largeRing->slot(frame + 1)},
                  {frameInput(true, false), cam.smallRing->slot(frame + 1)}};
    } else {
        for (std::uint64_t s = first ? 0 : frame; s < (first ? slots : frame + 1); ++s) {
            const NetworkBinding towerIo[] = {{frameInput(false, true), cam.largeInput.view()},
                                              {frameInput(false, false), cam.smallInput.view()},
                                              {towerFeatures(false, true), cam.largeRing->slot(s)},
                                              {towerFeatures(false, false), cam.smallRing->slot(s)}};
            VKFACE_TRY(cam.towers->record(r, towerIo));
        }
        inputs = {{towerFeatures(false, true), cam.largeRing->slot(frame)},
                  {towerFeatures(false, false), cam.smallRing->slot(frame)},
                  {towerFeatures(true, true), cam.largeRing->slot(frame + 1)},
                  {towerFeatures(true, false), cam.smallRing->slot(frame + 1)}};
    }
    // Slot frame+1 is frame t-k: with k+1 slots, (t - k) mod (k+1) = (t + 1) mod (k+1).
    if (&cam == mouth_.get()) {
        inputs.push_back({networkOutput(NetworkKind::MouthExpression), expression_.view()});
    } else {
        inputs.push_back({networkOutput(NetworkKind::EyeExpression), eyeNetworkOutput()});
    }
    return inputs;
}

Result<void> FaceModel::recordFrame(Recorder& r, std::uint64_t frame) const {
    if (eyeApart()) {
        return makeError("this model's eye step runs on a device context of its own: a frame of both cameras is two "
                         "submissions, not one recording");
    }
    return recordSteps(r, frame, frame);
}

Result<void> FaceModel::recordSteps(Recorder& r, std::optional<std::uint64_t> mouthFrame,
                                    std::optional<std::uint64_t> eyeFrame) const {
    // Work submitted before (reading the rings, the frame buffers, the weights: the renderer's vertex shader
    // too) finishes before this one writes them. An eye step on a context of its own writes nothing the
    // renderer reads, and its queue may not do graphics.
    const bool renderReads = mouthFrame || !eyeApart();
    const VkPipelineStageFlags readers = renderReads ? VK_PIPELINE_STAGE_VERTEX_SHADER_BIT : 0;
    r.barrier(kAllWork | readers, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT,
              kAllWork, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
    struct Part {
        const CameraState* cam;
        std::uint64_t frame;
    };
    std::vector<Part> parts;
    if (mouthFrame) {
        parts.push_back({mouth_.get(), *mouthFrame});
    }
    if (eyeFrame) {
        parts.push_back({eye_.get(), *eyeFrame});
    }
    // The frames uploaded behind one barrier, then their preprocessing (each scale's first passes together, then
    // the second: Preprocess::record), then the networks.
    for (const Part& p : parts) {
        recordUpload(r, *p.cam);
    }
    if (mouthFrame && eyeApart()) {
        // The eye's latest weights, which its own context's step left on the host, into the weights the
        // renderer reads (made visible by the barrier after the gate).
        const VkBufferCopy eye{0, VkDeviceSize(weights_.view().offset + 50) * 4, 7 * sizeof(float)};
        vkCmdCopyBuffer(r.commandBuffer(), eyeToWeights_.handle(), weights_.buffer().handle(), 1, &eye);
    }
    r.barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
              VK_ACCESS_SHADER_READ_BIT);
    std::vector<ops::Preprocess::Job> jobs;
    if (config_.sharedTowers) {
        for (const Part& p : parts) {
            preprocessJobs(*p.cam, 0, jobs);
        }
    } else {
        // A history's first frame fills every slot, so I^(t-k) exists from the start; slot by slot, so that each
        // round of Preprocess::record has both cameras' ops.
        const std::uint64_t slots = config_.frameOffset + 1;
        for (std::uint64_t s = 0; s < slots; ++s) {
            for (const Part& p : parts) {
                if (p.frame == 0 || s == 0) {
                    preprocessJobs(*p.cam, p.frame == 0 ? s : p.frame, jobs);
                }
            }
        }
    }
    ops::Preprocess::record(r, jobs);
    if (mouthFrame && rest_) {
        // This frame's reference (the frame itself on a restart) into the neutral network's rest.*, after the
        // preprocessing and before the networks (whose first barrier separates them).
        r.computeBarrier();
        for (const bool large : {true, false}) {
            rest_->op.recordStart(r, rest_->views(large, mouthFrameView(*mouthFrame, large)));
        }
    }
    std::vector<std::vector<NetworkBinding>> io;
    std::vector<NetworkRun> runs;
    io.reserve(3);
    for (const Part& p : parts) {
        VKFACE_ASSIGN(std::vector<NetworkBinding> bindings, networkBindings(r, *p.cam, p.frame));
        io.push_back(std::move(bindings));
        runs.push_back({p.cam->net.get(), io.back()});
    }
    if (mouthFrame) {
        std::vector<NetworkBinding> neutralIo = {{frameInput(false, true), mouthFrameView(*mouthFrame, true)},
                                                 {frameInput(false, false), mouthFrameView(*mouthFrame, false)}};
        if (rest_) {
            neutralIo.push_back({restInput(true), rest_->input[0].view()});
            neutralIo.push_back({restInput(false), rest_->input[1].view()});
        }
        neutralIo.push_back({networkOutput(NetworkKind::Neutral), logit_.view()});
        io.push_back(std::move(neutralIo));
        runs.push_back({neutral_.get(), io.back()});
    }
    // The networks layer by layer: one barrier for each layer of all of them.
    VKFACE_TRY(Network::recordAll(r, runs));
    // The weights leave in the rig's range [0, 1]: the gate clamps the mouth's, the eye's are clamped in place.
    r.computeBarrier();
    if (mouthFrame) {
        gate_.record(r, logit_.view(), expression_.view(), weights_.view().features(0, 50));
        if (rest_) {
            // After the neutral network wrote its logit (the barrier above): the running reference from its input.
            for (const bool large : {true, false}) {
                rest_->op.recordMove(r, logit_.view(), rest_->views(large, mouthFrameView(*mouthFrame, large)));
            }
        }
    }
    if (eyeFrame) {
        // The two ops' bindings overlap where the slices meet (the storage-buffer offset alignment).
        r.computeBarrier();
        const TensorView eye = eyeNetworkOutput();
        eyeRange_.record(r, eye, eye);
    }
    // The weights are read next by the renderer (vertex or compute), a copy or the host.
    r.barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
              VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
              VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | readers | VK_PIPELINE_STAGE_TRANSFER_BIT |
                  VK_PIPELINE_STAGE_HOST_BIT,
              VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT);
    if (mouthFrame) {
        const TensorView w = weights_.view(), l = logit_.view();
        const VkBufferCopy weights{VkDeviceSize(w.offset) * 4, 0, 57 * sizeof(float)};
        const VkBufferCopy logit{VkDeviceSize(l.offset) * 4, 57 * sizeof(float), sizeof(float)};
        vkCmdCopyBuffer(r.commandBuffer(), weights_.buffer().handle(), mouthOutput_.handle(), 1, &weights);
        vkCmdCopyBuffer(r.commandBuffer(), logit_.buffer().handle(), mouthOutput_.handle(), 1, &logit);
    }
    if (eyeFrame) {
        const TensorView w = eyeNetworkOutput();
        const VkBufferCopy eye{VkDeviceSize(w.offset) * 4, 0, 7 * sizeof(float)};
        vkCmdCopyBuffer(r.commandBuffer(), w.buffer, eyeOutput_.handle(), 1, &eye);
    }
    r.barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
              VK_ACCESS_HOST_READ_BIT);
    return {};
}

TensorView FaceModel::eyeNetworkOutput() const {
    return eyeApart() ? eye_->output.view() : weights_.view().features(50, 7);
}

std::size_t FaceModel::commandIndex(std::uint64_t t) const {
    // Command buffer 0 runs a history's first frame; buffer 1 + p runs the frames t with t mod (k+1) == p.
    const std::uint32_t phases = config_.frameOffset + 1;
    return t == 0 ? 0 : 1 + t % phases;
}

Result<void> FaceModel::ensureCommands(std::unique_ptr<RecordedCommands>& commands, const char* name, bool mouth,
                                       bool eye) {
    if (commands) {
        return {};
    }
    const std::uint32_t phases = config_.frameOffset + 1;
    // The eye's step alone runs on the eye's context (the same as the mouth's unless it has its own).
    DeviceContext& device = eye && !mouth ? *eyeDevice_ : *device_;
    VKFACE_ASSIGN(RecordedCommands recorded, RecordedCommands::create(device, name, phases + 1));
    for (std::uint32_t i = 0; i <= phases; ++i) {
        const std::uint64_t frame = i == 0 ? 0 : phases + (i - 1);
        VKFACE_TRY(recorded.record(i, [&](Recorder& r) {
            return recordSteps(r, mouth ? std::optional(frame) : std::nullopt,
                               eye ? std::optional(frame) : std::nullopt);
        }));
    }
    commands = std::make_unique<RecordedCommands>(std::move(recorded));
    return {};
}

Result<void> FaceModel::step() {
    if (eyeApart()) {
        // The eye first, so that the mouth step brings this frame's eye weights into the weight buffer.
        VKFACE_TRY(stepEye());
        return stepMouth();
    }
    if (mouthFrame_ != eyeFrame_) {
        VKFACE_TRY(stepMouth());
        return stepEye();
    }
    VKFACE_TRY(ensureCommands(bothCommands_, "face frame", true, true));
    VKFACE_ASSIGN(const bool restarted, beforeMouthStep());
    VKFACE_TRY(bothCommands_->submitAndWait(commandIndex(mouthFrame_)));
    afterMouthStep(restarted);
    ++mouthFrame_;
    ++eyeFrame_;
    ++mouthRun_;
    ++eyeRun_;
    return {};
}

Result<void> FaceModel::stepMouth() {
    VKFACE_TRY(ensureCommands(mouthCommands_, "mouth step", true, false));
    if (eyeApart()) {
        // No mouth step is in flight (this thread waits for each), so the buffer its copy reads is free.
        std::lock_guard lock(eyeMutex_);
        std::memcpy(eyeToWeights_.mapped(), latestEye_.data(), sizeof(latestEye_));
    }
    VKFACE_ASSIGN(const bool restarted, beforeMouthStep());
    VKFACE_TRY(mouthCommands_->submitAndWait(commandIndex(mouthFrame_)));
    afterMouthStep(restarted);
    ++mouthFrame_;
    ++mouthRun_;
    return {};
}

Result<void> FaceModel::stepEye() {
    VKFACE_TRY(ensureCommands(eyeCommands_, "eye step", false, true));
    VKFACE_TRY(eyeCommands_->submitAndWait(commandIndex(eyeFrame_)));
    if (eyeApart()) {
        std::lock_guard lock(eyeMutex_);
        std::memcpy(latestEye_.data(), eyeOutput_.mapped(), sizeof(latestEye_));
    }
    ++eyeFrame_;
    ++eyeRun_;
    return {};
}

void FaceModel::resetHistory(Camera camera) {
    (camera == Camera::Mouth ? mouthFrame_ : eyeFrame_) = 0;
    if (camera == Camera::Mouth && rest_) {
        rest_->state = {};
    }
}

FaceModel::MouthOutput FaceModel::mouthOutput() const {
    const float* values = static_cast<const float*>(mouthOutput_.mapped());
    return {std::vector<float>(values, values + 57), values[57]};
}

std::array<float, 7> FaceModel::eyeOutput() const {
    std::array<float, 7> out{};
    std::memcpy(out.data(), eyeOutput_.mapped(), sizeof(out));
    return out;
}

Result<float> FaceModel::readLogit() const {
    VKFACE_ASSIGN(std::vector<float> v, logit_.download());
    return v[0];
}

Result<std::map<std::string, std::vector<float>>> FaceModel::readNetworkInputs(NetworkKind kind) const {
    if (config_.sharedTowers) {
        return makeError("with shared towers the model keeps tower outputs, not preprocessed frames");
    }
    const bool eye = kind == NetworkKind::EyeExpression;
    const std::uint64_t next = eye ? eyeFrame_ : mouthFrame_;
    if (next == 0) {
        return makeError(fmt::format("no {} frame has run yet (since its history started)", eye ? "eye" : "mouth"));
    }
    const CameraState& cam = eye ? *eye_ : *mouth_;
    const std::uint64_t t = next - 1;
    auto read = [&](const TensorRing& ring, std::uint64_t slot) -> Result<std::vector<float>> {
        const TensorView v = ring.slot(slot);
        std::vector<float> values(v.shape.elements());
        VKFACE_TRY(downloadBytes(*cam.device, ring.storage().buffer(), std::uint64_t(v.offset) * 4,
                                 std::as_writable_bytes(std::span(values))));
        return values;
    };
    std::map<std::string, std::vector<float>> out;
    // Slot t + 1 is frame t - k; before frame k it still holds frame 0, which is what the network read.
    for (bool previous : usesTwoFrames(kind) ? std::vector<bool>{false, true} : std::vector<bool>{false}) {
        const std::uint64_t slot = previous ? t + 1 : t;
        VKFACE_ASSIGN(out[frameInput(previous, true)], read(*cam.largeRing, slot));
        VKFACE_ASSIGN(out[frameInput(previous, false)], read(*cam.smallRing, slot));
    }
    if (kind == NetworkKind::Neutral) {
        VKFACE_TRY(readRestInputs(out));
    }
    return out;
}

FaceModelMemory FaceModel::memory() const {
    FaceModelMemory m;
    for (const Network* n : networks()) {
        m.networks.weights += n->memory().weights;
        m.networks.activations += n->memory().activations;
        m.networks.io += n->memory().io;
    }
    for (const CameraState* c : {mouth_.get(), eye_.get()}) {
        m.rings += c->largeRing->storage().buffer().size() + c->smallRing->storage().buffer().size();
        m.frames += c->staging.size() + c->frame.size();
        if (c->largeInput.buffer()) {
            m.frames += c->largeInput.buffer().size() + c->smallInput.buffer().size();
        }
    }
    m.frames += expression_.buffer().size() + logit_.buffer().size() + weights_.buffer().size() + mouthOutput_.size() +
                eyeOutput_.size();
    if (eyeApart()) {
        m.frames += eye_->output.buffer().size() + eyeToWeights_.size();
    }
    m.rest = restMemory();
    return m;
}

std::vector<const Network*> FaceModel::networks() const {
    std::vector<const Network*> out;
    for (const CameraState* c : {mouth_.get(), eye_.get()}) {
        if (c->towers) {
            out.push_back(c->towers.get());
        }
        out.push_back(c->net.get());
    }
    out.push_back(neutral_.get());
    return out;
}

} // namespace vkface::face
