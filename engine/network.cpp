#include "engine/network.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface {

namespace {

// The byte range a view touches in its buffer, for deciding where barriers go.
struct Range {
    VkBuffer buffer = VK_NULL_HANDLE;
    std::uint64_t begin = 0, end = 0;
    bool overlaps(const Range& o) const { return buffer == o.buffer && begin < o.end && o.begin < end; }
};

Range rangeOf(const TensorView& v) {
    const std::uint64_t first = v.offset;
    const std::uint64_t last = v.offset + std::uint64_t(v.shape.n - 1) * v.batchStride + v.shape.perItem();
    return {v.buffer, first * 4, last * 4};
}

const graph::TensorData& constant(const graph::Graph& g, const std::string& name) {
    auto it = g.initializers.find(name);
    VKFACE_CHECK(it != g.initializers.end());
    return it->second;
}

// Convolutions one dispatch of the step holds: the step's and its siblings'.
std::uint32_t instancesOf(const plan::Step& step) {
    return static_cast<std::uint32_t>(step.siblings.size() + 1);
}

} // namespace

Network::~Network() = default;

std::vector<TunableLayer> Network::tunableLayers() const {
    std::vector<TunableLayer> layers;
    for (std::size_t i = 0; i < ops_.size(); ++i) {
        const plan::Step& step = plan_.steps[i];
        if (const auto* conv = std::get_if<ops::Conv2d>(&ops_[i])) {
            layers.push_back({options_.kernelPrefix + step.label(), conv->config(), instancesOf(step), plan_.batch});
        } else if (const auto* fc = std::get_if<ops::FullyConnected>(&ops_[i])) {
            layers.push_back({options_.kernelPrefix + step.label(), fc->config(), 1, plan_.batch});
        }
    }
    return layers;
}

Result<std::unique_ptr<Network>> Network::create(DeviceContext& device, graph::Graph graph,
                                                 const NetworkOptions& options) {
    VKFACE_TRY(graph.validate());
    std::unique_ptr<Network> net(new Network());
    net->device_ = &device;
    net->options_ = options;
    VKFACE_ASSIGN(net->plan_, plan::planNetwork(graph, options.batch, options.mergeSiblings));
    net->graph_ = std::move(graph);
    VKFACE_TRY(net->instantiate());
    net->options_.tunings = nullptr; // read by instantiate() only; the caller's may not outlive the network
    return net;
}

Result<Network::Op> Network::makeOp(const plan::Step& step) {
    DeviceContext& device = *device_;
    const std::string name = options_.kernelPrefix + step.label();
    const graph::Graph& g = graph_;
    switch (step.kind) {
    case plan::StepKind::Conv2d: {
        ops::Conv2dConfig conv = step.conv;
        // fp16 storage under int8 too (NetworkOptions::precision).
        conv.precision = options_.precision == Precision::Fp32 ? Precision::Fp32 : Precision::Fp16;
        const std::optional<ops::Conv2dTiling> tuned =
            options_.tunings ? options_.tunings->conv2d(conv, instancesOf(step), plan_.batch) : std::nullopt;
        tunedLayers_ += tuned.has_value();
        VKFACE_ASSIGN(ops::Conv2d op, tuned ? ops::Conv2d::create(device, conv, *tuned, name)
                                            : ops::Conv2d::create(device, conv, name));
        // The weight sets in order: the step's, then each sibling's that is not a repeat.
        std::vector<float> weights, bias;
        std::uint32_t sets = 0;
        auto add = [&](const plan::Step& member) {
            if (member.weightSet < sets) {
                return;
            }
            VKFACE_CHECK(member.weightSet == sets);
            ++sets;
            const std::vector<float>& w = constant(g, member.weights).values;
            weights.insert(weights.end(), w.begin(), w.end());
            if (!member.bias.empty()) {
                const std::vector<float>& b = constant(g, member.bias).values;
                bias.insert(bias.end(), b.begin(), b.end());
            }
        };
        add(step);
        for (const plan::Step& sib : step.siblings) {
            add(sib);
        }
        VKFACE_TRY(op.upload(weights, bias));
        return Op(std::move(op));
    }
    case plan::StepKind::MaxPool2d: {
        VKFACE_ASSIGN(ops::MaxPool2d op, ops::MaxPool2d::create(device, step.pool, name));
        return Op(std::move(op));
    }
    case plan::StepKind::FullyConnected: {
        ops::FullyConnectedConfig c;
        c.inFeatures = step.inFeatures, c.outFeatures = step.outFeatures, c.relu = step.relu;
        c.precision = options_.precision, c.maxBatch = plan_.batch;
        const std::optional<ops::FullyConnectedTiling> tuned =
            options_.tunings ? options_.tunings->fullyConnected(c) : std::nullopt;
        tunedLayers_ += tuned.has_value();
        VKFACE_ASSIGN(ops::FullyConnected op, tuned ? ops::FullyConnected::create(device, c, *tuned, name)
                                                    : ops::FullyConnected::create(device, c, name));
        const std::vector<float>& src = constant(g, step.weights).values;
        std::vector<float> w(std::size_t(c.inFeatures) * c.outFeatures);
        // Column s of the layer's weights multiplies stored input feature s: the graph's feature inputOrder[s].
        VKFACE_CHECK(step.inputOrder.empty() || step.inputOrder.size() == c.inFeatures);
        for (std::uint32_t o = 0; o < c.outFeatures; ++o) {
            for (std::uint32_t s = 0; s < c.inFeatures; ++s) {
                const std::uint32_t k = step.inputOrder.empty() ? s : step.inputOrder[s];
                const float v = step.transposeWeights ? src[std::size_t(k) * c.outFeatures + o]
                                                      : src[std::size_t(o) * c.inFeatures + k];
                w[std::size_t(o) * c.inFeatures + s] = v * step.weightScale;
            }
        }
        std::vector<float> b;
        if (!step.bias.empty()) {
            const std::vector<float>& bv = constant(g, step.bias).values;
            b.resize(c.outFeatures);
            for (std::uint32_t o = 0; o < c.outFeatures; ++o) {
                b[o] = (bv.size() == 1 ? bv[0] : bv[o]) * step.biasScale;
            }
        }
        VKFACE_TRY(op.upload(w, b));
        return Op(std::move(op));
    }
    case plan::StepKind::Activation: {
        const std::uint32_t perItem = static_cast<std::uint32_t>(plan_.values[step.inputs[0]].shape.perItem());
        VKFACE_ASSIGN(ops::Activation op, ops::Activation::create(device, step.activation, perItem, name));
        return Op(std::move(op));
    }
    case plan::StepKind::Elementwise: {
        const std::uint32_t perItem = static_cast<std::uint32_t>(plan_.values[step.inputs[0]].shape.perItem());
        VKFACE_ASSIGN(ops::Elementwise op,
                      ops::Elementwise::create(device, step.binary, step.broadcast, perItem, name));
        if (!step.constant.empty()) {
            VKFACE_TRY(op.uploadConstant(constant(g, step.constant).values));
        }
        return Op(std::move(op));
    }
    case plan::StepKind::Copy: {
        VKFACE_ASSIGN(ops::Concat op, ops::Concat::create(device, name));
        return Op(std::move(op));
    }
    }
    return makeError("unknown step");
}

Result<void> Network::instantiate() {
    const MemoryStats before = device_->memoryStats();
    for (const plan::Step& step : plan_.steps) {
        Result<Op> op = makeOp(step);
        if (!op) {
            return std::move(op).error().context(fmt::format("{}: node '{}'", options_.name, step.label()));
        }
        ops_.push_back(std::move(op).value());
    }
    const std::uint64_t weightsEnd = device_->memoryStats().currentBytes;
    if (plan_.arenaElements > 0) {
        VKFACE_ASSIGN(arena_, Tensor::create(*device_, {{1, static_cast<std::uint32_t>(plan_.arenaElements), 1, 1}},
                                             options_.name + " activations"));
    }
    const std::uint64_t arenaEnd = device_->memoryStats().currentBytes;
    // The inputs side by side in one buffer, each at a 64-byte boundary.
    std::vector<std::uint32_t> offsets;
    std::uint64_t inputElements = 0;
    for (int v : plan_.inputValues) {
        offsets.push_back(static_cast<std::uint32_t>(inputElements));
        inputElements += (plan_.values[v].shape.elements() + 15) / 16 * 16;
    }
    if (inputElements > 0) {
        if (inputElements * 4 > device_->limits().maxStorageBufferRange) {
            return makeError(fmt::format("{}: its inputs take {} bytes, more than one buffer binding holds ({})",
                                         options_.name, inputElements * 4, device_->limits().maxStorageBufferRange));
        }
        VKFACE_ASSIGN(inputStorage_, Tensor::create(*device_, {{1, static_cast<std::uint32_t>(inputElements), 1, 1}},
                                                    options_.name + " inputs"));
    }
    for (std::size_t i = 0; i < plan_.inputValues.size(); ++i) {
        const plan::Value& v = plan_.values[plan_.inputValues[i]];
        TensorView view = inputStorage_.view();
        view.offset = offsets[i];
        view.shape = v.shape;
        view.batchStride = static_cast<std::uint32_t>(v.shape.perItem());
        inputs_.push_back(view);
    }
    for (int v : plan_.outputValues) {
        VKFACE_ASSIGN(Tensor t, Tensor::create(*device_, {plan_.values[v].shape}, plan_.values[v].name));
        outputs_.push_back(std::move(t));
    }
    const std::uint64_t end = device_->memoryStats().currentBytes;
    memory_.weights = weightsEnd - before.currentBytes;
    memory_.activations = arenaEnd - weightsEnd;
    memory_.io = end - arenaEnd;
    return {};
}

Result<std::size_t> Network::inputIndex(std::string_view name) const {
    for (std::size_t i = 0; i < graph_.inputs.size(); ++i) {
        if (graph_.inputs[i].name == name) {
            return i;
        }
    }
    return makeError(fmt::format("{} has no input named '{}'", options_.name, name));
}

Result<std::size_t> Network::outputIndex(std::string_view name) const {
    for (std::size_t i = 0; i < graph_.outputs.size(); ++i) {
        if (graph_.outputs[i].name == name) {
            return i;
        }
    }
    return makeError(fmt::format("{} has no output named '{}'", options_.name, name));
}

// The byte ranges written and read since the last barrier, shared by the networks recorded together.
struct Network::Hazards {
    std::vector<Range> written, read;
};

Result<std::vector<TensorView>> Network::rootViews(std::span<const NetworkBinding> bindings) const {
    std::vector<TensorView> roots(plan_.roots.size());
    for (std::size_t r = 0; r < plan_.roots.size(); ++r) {
        const plan::Root& root = plan_.roots[r];
        if (root.kind == plan::RootKind::Arena) {
            roots[r] = arena_.view();
            roots[r].offset = static_cast<std::uint32_t>(root.arenaOffset);
            roots[r].batchStride = root.perItem;
            roots[r].shape = {plan_.batch, root.perItem, 1, 1};
        } else {
            roots[r] = root.kind == plan::RootKind::Input ? inputs_[root.io] : outputs_[root.io].view();
        }
    }
    for (const NetworkBinding& b : bindings) {
        bool found = false;
        for (std::size_t r = 0; r < plan_.roots.size(); ++r) {
            const plan::Root& root = plan_.roots[r];
            const std::vector<graph::ValueInfo>& io =
                root.kind == plan::RootKind::Input ? graph_.inputs : graph_.outputs;
            if (root.kind == plan::RootKind::Arena || io[root.io].name != b.tensor) {
                continue;
            }
            const Shape expected =
                root.kind == plan::RootKind::Input ? inputs_[root.io].shape : outputs_[root.io].shape();
            if (b.view.shape != expected || !b.view.fitsBuffer()) {
                return makeError(fmt::format("{}: the view bound to '{}' has shape {} (or does not fit its buffer); "
                                             "the network needs {}",
                                             options_.name, b.tensor, toString(b.view.shape), toString(expected)));
            }
            roots[r] = b.view;
            found = true;
        }
        if (!found) {
            return makeError(fmt::format("{} has no input or output named '{}'", options_.name, b.tensor));
        }
    }
    return roots;
}

Result<void> Network::record(Recorder& recorder, std::span<const NetworkBinding> bindings) const {
    const NetworkRun run{this, bindings};
    return recordAll(recorder, std::span(&run, 1));
}

Result<void> Network::recordAll(Recorder& recorder, std::span<const NetworkRun> runs) {
    std::vector<std::vector<TensorView>> roots;
    for (const NetworkRun& run : runs) {
        VKFACE_ASSIGN(std::vector<TensorView> views, run.network->rootViews(run.bindings));
        roots.push_back(std::move(views));
    }
    recorder.computeBarrier();
    Hazards hazards;
    // Depth by depth (the plans are in order of depth), every network's steps of that depth. Steps of one depth
    // do not depend on each other, but one may still need a barrier after another (a merged dispatch binds the
    // span of its members' tensors, which can enclose another step's): those wait until every step of the depth
    // that needs none is recorded, so that one barrier serves them all and the next depth's steps that read
    // only the others need none of their own.
    std::vector<std::size_t> next(runs.size(), 0);
    for (std::uint32_t depth = 0;; ++depth) {
        bool left = false;
        std::vector<std::pair<std::size_t, std::size_t>> pending; // (run, step) of this depth, in order
        for (std::size_t i = 0; i < runs.size(); ++i) {
            const std::vector<plan::Step>& steps = runs[i].network->plan_.steps;
            for (; next[i] < steps.size() && steps[next[i]].depth <= depth; ++next[i]) {
                pending.emplace_back(i, next[i]);
            }
            left = left || next[i] < steps.size();
        }
        // Every step that needs no barrier, then a barrier for the first that does, and again.
        while (!pending.empty()) {
            std::vector<std::pair<std::size_t, std::size_t>> waiting;
            for (const auto& [i, s] : pending) {
                if (!runs[i].network->recordStep(recorder, roots[i], s, hazards, true)) {
                    waiting.emplace_back(i, s);
                }
            }
            if (!waiting.empty() && waiting.size() == pending.size()) {
                runs[waiting[0].first].network->recordStep(recorder, roots[waiting[0].first], waiting[0].second,
                                                           hazards, false);
                waiting.erase(waiting.begin());
            }
            pending = std::move(waiting);
        }
        if (!left) {
            return {};
        }
    }
}

bool Network::recordStep(Recorder& recorder, const std::vector<TensorView>& roots, std::size_t s, Hazards& hazards,
                         bool unlessBarrier) const {
    std::vector<Range>& written = hazards.written;
    std::vector<Range>& read = hazards.read;
    auto viewOf = [&](int id) {
        const plan::Value& v = plan_.values[id];
        TensorView out = roots[v.root];
        out.offset += v.itemOffset;
        out.shape = v.shape;
        return out;
    };
    const plan::Step& step = plan_.steps[s];
    std::vector<TensorView> in;
    for (int v : step.inputs) {
        in.push_back(viewOf(v));
    }
    const TensorView out = viewOf(step.output);
    // A step with siblings binds the span of its members' tensors in each buffer: its ranges are those spans.
    std::vector<ops::Conv2d::Instance> instances;
    std::vector<Range> reads, writes;
    if (step.siblings.empty()) {
        for (const TensorView& v : in) {
            reads.push_back(rangeOf(v));
        }
        writes.push_back(rangeOf(out));
    } else {
        instances.push_back({in[0], out, step.weightSet});
        for (const plan::Step& sib : step.siblings) {
            instances.push_back({viewOf(sib.inputs[0]), viewOf(sib.output), sib.weightSet});
        }
        auto hull = [](std::vector<Range>& ranges, const Range& r) {
            for (Range& o : ranges) {
                if (o.buffer == r.buffer) {
                    o.begin = std::min(o.begin, r.begin);
                    o.end = std::max(o.end, r.end);
                    return;
                }
            }
            ranges.push_back(r);
        };
        for (const ops::Conv2d::Instance& i : instances) {
            hull(reads, rangeOf(i.input));
            hull(writes, rangeOf(i.output));
        }
    }
    bool hazard = false;
    for (const Range& w : written) {
        for (const Range& r : reads) {
            hazard = hazard || w.overlaps(r);
        }
        for (const Range& o : writes) {
            hazard = hazard || w.overlaps(o);
        }
    }
    for (const Range& r : read) {
        for (const Range& o : writes) {
            hazard = hazard || r.overlaps(o);
        }
    }
    if (hazard && unlessBarrier) {
        return false;
    }
    if (hazard) {
        recorder.computeBarrier();
        written.clear();
        read.clear();
    }
    read.insert(read.end(), reads.begin(), reads.end());
    written.insert(written.end(), writes.begin(), writes.end());

    std::visit(
        [&](const auto& op) {
            using T = std::decay_t<decltype(op)>;
            if constexpr (std::is_same_v<T, ops::Elementwise>) {
                if (in.size() == 1) {
                    op.record(recorder, in[0], out);
                } else {
                    op.record(recorder, in[0], in[1], out);
                }
            } else if constexpr (std::is_same_v<T, ops::Conv2d>) {
                if (instances.empty()) {
                    op.record(recorder, in[0], out);
                } else {
                    op.record(recorder, instances);
                }
            } else {
                op.record(recorder, in[0], out);
            }
        },
        ops_[s]);
    return true;
}

Result<void> Network::run() {
    if (!runCommands_) {
        VKFACE_ASSIGN(RecordedCommands commands, RecordedCommands::create(*device_, options_.name));
        VKFACE_TRY(commands.record(0, [&](Recorder& r) { return record(r); }));
        runCommands_ = std::make_unique<RecordedCommands>(std::move(commands));
    }
    return runCommands_->submitAndWait(0);
}

Result<void> Network::setInput(std::string_view name, std::span<const float> values) {
    VKFACE_ASSIGN(std::size_t i, inputIndex(name));
    if (values.size() != inputs_[i].shape.elements()) {
        return makeError(fmt::format("{}: input '{}' takes {} values ({}), not {}", options_.name, name,
                                     inputs_[i].shape.elements(), toString(inputs_[i].shape), values.size()));
    }
    return uploadBytes(*device_, inputStorage_.buffer(), std::uint64_t(inputs_[i].offset) * 4, std::as_bytes(values));
}

Result<std::vector<float>> Network::readOutput(std::string_view name) const {
    VKFACE_ASSIGN(std::size_t i, outputIndex(name));
    return outputs_[i].download();
}

std::vector<StepInfo> Network::steps() const {
    std::vector<StepInfo> out;
    for (std::size_t s = 0; s < plan_.steps.size(); ++s) {
        const plan::Step& step = plan_.steps[s];
        StepInfo info;
        info.name = step.label();
        info.fused = step.fused;
        Shape in = plan_.values[step.inputs[0]].shape;
        info.shapes = toString(in) + " -> " + toString(plan_.values[step.output].shape);
        std::visit(
            [&](const auto& op) {
                using T = std::decay_t<decltype(op)>;
                if constexpr (std::is_same_v<T, ops::Conv2d>) {
                    info.kernel = "conv2d";
                    info.flops = op.flops(plan_.batch) * (1 + step.siblings.size());
                    info.weightBytes = op.weightBytes();
                } else if constexpr (std::is_same_v<T, ops::FullyConnected>) {
                    info.kernel = fmt::format("fully_connected ({})", precisionInfo(options_.precision).name);
                    info.flops = op.flops(plan_.batch);
                    info.weightBytes = op.weightBytes();
                } else if constexpr (std::is_same_v<T, ops::MaxPool2d>) {
                    info.kernel = "maxpool2d";
                    info.flops = plan_.values[step.output].shape.elements() * op.config().kernelH * op.config().kernelW;
                } else if constexpr (std::is_same_v<T, ops::Activation>) {
                    info.kernel = ops::activationName(op.kind());
                    info.flops = in.elements();
                } else if constexpr (std::is_same_v<T, ops::Elementwise>) {
                    info.kernel = "elementwise";
                    info.flops = in.elements();
                } else {
                    info.kernel = "concat (copy)";
                }
            },
            ops_[s]);
        out.push_back(std::move(info));
    }
    return out;
}

std::uint64_t Network::flops() const {
    std::uint64_t total = 0;
    for (const StepInfo& s : steps()) {
        total += s.flops;
    }
    return total;
}

} // namespace vkface
