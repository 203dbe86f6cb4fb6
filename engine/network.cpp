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

} // namespace

Network::~Network() = default;

std::vector<TunableLayer> Network::tunableLayers() const {
    std::vector<TunableLayer> layers;
    for (std::size_t i = 0; i < layers_.size(); ++i) {
        const plan::Step& step = plan_.steps[i];
        if (std::optional<TunableLayer> layer = layers_[i]->tunable(plan_, step)) {
            layer->name = options_.kernelPrefix + step.label();
            layers.push_back(std::move(*layer));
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

Result<void> Network::instantiate() {
    const MemoryStats before = device_->memoryStats();
    for (const plan::Step& step : plan_.steps) {
        const LayerContext context{.device = *device_,
                                   .graph = graph_,
                                   .plan = plan_,
                                   .precision = options_.precision,
                                   .tunings = options_.tunings,
                                   .name = options_.kernelPrefix + step.label()};
        Result<std::unique_ptr<NetworkLayer>> layer = step.kind->instantiate(context, step);
        if (!layer) {
            return std::move(layer).error().context(fmt::format("{}: node '{}'", options_.name, step.label()));
        }
        tunedLayers_ += layer.value()->tuned();
        layers_.push_back(std::move(layer).value());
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
    StepViews views;
    for (int v : step.inputs) {
        views.inputs.push_back(viewOf(v));
    }
    views.output = viewOf(step.output);
    // A step with siblings binds the span of its members' tensors in each buffer: its ranges are those spans.
    std::vector<Range> reads, writes;
    if (step.siblings.empty()) {
        for (const TensorView& v : views.inputs) {
            reads.push_back(rangeOf(v));
        }
        writes.push_back(rangeOf(views.output));
    } else {
        views.members.push_back({views.inputs[0], views.output, step.weightSet});
        for (const plan::Step& sib : step.siblings) {
            views.members.push_back({viewOf(sib.inputs[0]), viewOf(sib.output), sib.weightSet});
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
        for (const StepViews::Member& m : views.members) {
            hull(reads, rangeOf(m.input));
            hull(writes, rangeOf(m.output));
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

    layers_[s]->record(recorder, views);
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
        StepCost cost = layers_[s]->cost(plan_, step);
        info.kernel = std::move(cost.kernel);
        info.flops = cost.flops;
        info.weightBytes = cost.weightBytes;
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
