#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::plan {

namespace detail {

namespace {
constexpr std::uint64_t kArenaAlignment = 16; // elements

// Numpy-style: does constant `c` broadcast over one item of `dims` (batch first) exactly, with only
// leading ones added?
bool broadcastsOverItem(const Dims& c, const Dims& dims) {
    Dims trimmed = c;
    while (!trimmed.empty() && trimmed.front() == 1 && trimmed.size() > dims.size() - 1) {
        trimmed.erase(trimmed.begin());
    }
    while (trimmed.size() < dims.size() - 1) {
        trimmed.insert(trimmed.begin(), 1);
    }
    return std::equal(trimmed.begin(), trimmed.end(), dims.begin() + 1);
}
} // namespace

Result<void> Builder::lowerBinary(const Node& n) {
    if (n.inputs.size() != 2) {
        return nodeError(n, "needs two inputs");
    }
    Step s;
    s.kind = StepKind::Elementwise;
    s.name = n.name;
    s.binary = n.op == "Add" ? ops::BinaryOp::Add : ops::BinaryOp::Mul;
    const bool firstConst = initializer(n.inputs[0]) != nullptr;
    const bool secondConst = initializer(n.inputs[1]) != nullptr;
    if (firstConst && secondConst) {
        return nodeError(n, "both operands are constants (fold them before export)");
    }
    int a = -1;
    if (firstConst || secondConst) {
        // Add and Mul commute: the computed tensor is operand a, the constant operand b.
        const std::string& constName = firstConst ? n.inputs[0] : n.inputs[1];
        VKFACE_ASSIGN(a, valueOf(n, firstConst ? 1 : 0));
        const TensorData* c = initializer(constName);
        if (c->isInteger) {
            return nodeError(n, "an integer constant operand is not supported");
        }
        if (c->elements() == 1) {
            s.broadcast = ops::Broadcast::Scalar;
        } else if (broadcastsOverItem(c->dims, value(a).dims)) {
            s.broadcast = ops::Broadcast::PerItem;
        } else {
            return nodeError(n, fmt::format("broadcasting a constant of shape {} over {} is not supported",
                                            dimsText(c->dims), dimsText(value(a).dims)));
        }
        s.constant = constName;
        s.inputs = {a};
    } else {
        VKFACE_ASSIGN(int x, valueOf(n, 0));
        VKFACE_ASSIGN(int y, valueOf(n, 1));
        if (value(x).dims == value(y).dims) {
            s.broadcast = ops::Broadcast::Same;
        } else if (value(y).shape.perItem() == 1 && value(y).shape.n == value(x).shape.n) {
            s.broadcast = ops::Broadcast::PerBatch;
        } else if (value(x).shape.perItem() == 1 && value(y).shape.n == value(x).shape.n) {
            s.broadcast = ops::Broadcast::PerBatch;
            std::swap(x, y);
        } else {
            return nodeError(n, fmt::format("broadcasting {} with {} is not supported", dimsText(value(x).dims),
                                            dimsText(value(y).dims)));
        }
        a = x;
        s.inputs = {x, y};
    }
    const std::string& aName = value(a).name;
    const bool inPlace = soleConsumer(aName) == &n && plan_.roots[value(a).root].kind == RootKind::Arena &&
                         (s.inputs.size() == 1 || value(s.inputs[1]).root != value(a).root);
    VKFACE_ASSIGN(s.output, addValue(n.outputs[0], value(a).dims, inPlace ? value(a).root : -1,
                                     inPlace ? value(a).itemOffset : 0));
    pushStep(std::move(s));
    lowered_.insert(n.name);
    return {};
}

Result<void> Builder::lowerReshape(const Node& n) {
    VKFACE_ASSIGN(int in, valueOf(n, 0));
    const Dims& d = value(in).dims;
    Dims out;
    if (n.op == "Flatten") {
        VKFACE_ASSIGN(std::int64_t axis, n.getInt("axis", 1));
        if (axis < 0) {
            axis += static_cast<std::int64_t>(d.size());
        }
        if (axis != 1) {
            return nodeError(n, fmt::format("axis={} would mix the batch into the features; only axis=1 is "
                                            "supported",
                                            axis));
        }
        out = {d[0], static_cast<std::int64_t>(product(d, 1))};
    } else {
        const TensorData* shape = n.inputs.size() > 1 ? initializer(n.inputs[1]) : nullptr;
        if (!shape || !shape->isInteger || shape->dims.size() != 1) {
            return nodeError(n, "the target shape must be a constant 1-D integer tensor");
        }
        VKFACE_ASSIGN(std::int64_t allowZero, n.getInt("allowzero", 0));
        if (allowZero) {
            return nodeError(n, "allowzero=1 is not supported");
        }
        int infer = -1;
        std::uint64_t known = 1;
        const std::uint64_t total = product(d);
        for (std::size_t i = 0; i < shape->ints.size(); ++i) {
            std::int64_t v = shape->ints[i];
            if (v == 0) {
                if (i >= d.size()) {
                    return nodeError(n, "a 0 in the target shape refers past the input's dimensions");
                }
                v = d[i];
            }
            if (v == -1) {
                if (infer >= 0) {
                    return nodeError(n, "more than one -1 in the target shape");
                }
                infer = static_cast<int>(i);
            } else if (v <= 0) {
                return nodeError(n, fmt::format("target dimension {} is invalid", v));
            } else if (known > total / static_cast<std::uint64_t>(v)) {
                // Checked before multiplying: huge sizes could wrap the product into a plausible count.
                return nodeError(n, fmt::format("cannot reshape {} to {}", dimsText(d), dimsText(shape->ints)));
            } else {
                known *= static_cast<std::uint64_t>(v);
            }
            out.push_back(v);
        }
        if (infer >= 0) {
            if (known == 0 || total % known) {
                return nodeError(n, fmt::format("cannot reshape {} to {}", dimsText(d), dimsText(shape->ints)));
            }
            out[infer] = static_cast<std::int64_t>(total / known);
        }
        if (out.empty() || product(out) != total || out[0] != d[0]) {
            return nodeError(n, fmt::format("reshaping {} to {} must keep the batch as the first dimension",
                                            dimsText(d), dimsText(out)));
        }
    }
    return alias(n, in, out);
}

Result<void> Builder::lowerConcat(const Node& n) {
    if (n.inputs.empty()) {
        return nodeError(n, "has no inputs");
    }
    VKFACE_ASSIGN(std::int64_t axis, n.getInt("axis", 1));
    VKFACE_ASSIGN(int first, valueOf(n, 0));
    const Dims base = value(first).dims;
    if (axis < 0) {
        axis += static_cast<std::int64_t>(base.size());
    }
    if (axis != 1) {
        return nodeError(n, fmt::format("concatenation along axis {} is not supported (only the feature or "
                                        "channel axis, 1)",
                                        axis));
    }
    std::vector<int> inputs;
    Dims out = base;
    out[1] = 0;
    for (std::size_t i = 0; i < n.inputs.size(); ++i) {
        VKFACE_ASSIGN(int v, valueOf(n, i));
        const Dims& d = value(v).dims;
        if (d.size() != base.size() || !std::equal(d.begin() + 2, d.end(), base.begin() + 2) || d[0] != base[0]) {
            return nodeError(n, fmt::format("input {} has shape {}, which does not line up with {}", i, dimsText(d),
                                            dimsText(base)));
        }
        out[1] += d[1];
        inputs.push_back(v);
    }
    VKFACE_ASSIGN(int result, addValue(n.outputs[0], out, -1, 0));
    const int root = value(result).root;

    // The inputs' places: the graph's order, or, where a fully connected layer alone reads the result (and can
    // take its weights' columns in any order), inputs of equal shapes side by side, each group where its first
    // member is. The towers of frame t and t-k at one scale share a dispatch that binds the span of their
    // outputs: side by side, that span holds nothing else, and the other scale's layer needs no barrier after it.
    std::vector<std::size_t> place(inputs.size());
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        place[i] = i;
    }
    const Node* reader = soleConsumer(n.outputs[0]);
    if (reader && (reader->op == "Gemm" || reader->op == "MatMul") && reader->inputs[0] == n.outputs[0]) {
        std::vector<std::size_t> order;
        std::vector<bool> taken(inputs.size(), false);
        for (std::size_t i = 0; i < inputs.size(); ++i) {
            if (taken[i]) {
                continue;
            }
            for (std::size_t j = i; j < inputs.size(); ++j) {
                if (!taken[j] && value(inputs[j]).dims == value(inputs[i]).dims) {
                    taken[j] = true;
                    order.push_back(j);
                }
            }
        }
        place = std::move(order);
    }
    std::vector<std::uint32_t> graphBegin(inputs.size(), 0);
    for (std::size_t i = 1; i < inputs.size(); ++i) {
        graphBegin[i] = graphBegin[i - 1] + static_cast<std::uint32_t>(value(inputs[i - 1]).shape.perItem());
    }
    std::vector<std::uint32_t> stored;
    for (std::size_t slot = 0; slot < place.size(); ++slot) {
        const std::uint32_t width = static_cast<std::uint32_t>(value(inputs[place[slot]]).shape.perItem());
        for (std::uint32_t f = 0; f < width; ++f) {
            stored.push_back(graphBegin[place[slot]] + f);
        }
    }
    if (!std::is_sorted(stored.begin(), stored.end())) {
        featureOrder_[result] = stored;
    }

    std::uint32_t begin = 0;
    for (std::size_t slot = 0; slot < place.size(); ++slot) {
        const std::size_t i = place[slot];
        const int v = inputs[i];
        const Value& x = value(v);
        const std::uint32_t width = static_cast<std::uint32_t>(x.shape.perItem());
        const int from = x.root;
        // In place when the input's storage is an arena root it fills exactly: its producer (and any op that
        // works in place after it) writes into the slice, and its other readers read the slice. A graph input,
        // a tensor that is itself a slice, or one that appears twice is copied.
        const bool inPlace = from != root && plan_.roots[from].kind == RootKind::Arena && x.itemOffset == 0 &&
                             plan_.roots[from].perItem == width;
        if (inPlace) {
            for (Value& other : plan_.values) {
                if (other.root == from) {
                    other.root = root;
                    other.itemOffset += begin;
                }
            }
            plan_.roots[from].merged = true;
        } else {
            Step copy;
            copy.kind = StepKind::Copy;
            copy.name = fmt::format("{}/{}", n.name, i);
            copy.inputs = {v};
            VKFACE_ASSIGN(copy.output, addValue(fmt::format("{}/slice{}", n.outputs[0], i), x.dims, root, begin));
            pushStep(std::move(copy));
        }
        begin += width;
    }
    ids_[n.outputs[0]] = result;
    lowered_.insert(n.name);
    return {};
}

// Graph outputs become roots the caller binds: the arena root that holds an output exactly is retyped;
// otherwise (an output that is a graph input, a slice, or shares a root with another output) it is copied.
Result<void> Builder::placeOutputs() {
    for (std::size_t i = 0; i < g_.outputs.size(); ++i) {
        auto it = ids_.find(g_.outputs[i].name);
        if (it == ids_.end()) {
            return makeError(fmt::format("graph output '{}' is not computed", g_.outputs[i].name));
        }
        const int v = it->second;
        Root& r = plan_.roots[value(v).root];
        if (r.kind == RootKind::Arena && value(v).itemOffset == 0 && r.perItem == value(v).shape.perItem()) {
            r.kind = RootKind::Output;
            r.io = i;
            plan_.outputValues.push_back(v);
            continue;
        }
        Step copy;
        copy.kind = StepKind::Copy;
        copy.name = g_.outputs[i].name + "/copy";
        copy.inputs = {v};
        const Dims dims = value(v).dims;
        VKFACE_ASSIGN(copy.output, addValue(g_.outputs[i].name + "/out", dims, -1, 0));
        plan_.roots[value(copy.output).root].kind = RootKind::Output;
        plan_.roots[value(copy.output).root].io = i;
        plan_.outputValues.push_back(copy.output);
        pushStep(std::move(copy));
    }
    return {};
}

// Convolutions of the same shapes whose inputs do not depend on each other become one step, at the place of
// the first: the later one moves up, which is safe when every step that writes its input's storage comes
// before that place (its output is written by it alone, into storage nothing reads before it). Siblings
// that use the same weights and bias share a weight set.
void Builder::mergeSiblings() {
    std::vector<Step> steps = std::move(plan_.steps);
    plan_.steps.clear();
    std::vector<bool> placed(steps.size(), false);
    auto writesRoot = [&](const Step& s, int root) {
        if (value(s.output).root == root) {
            return true;
        }
        for (const Step& sib : s.siblings) {
            if (value(sib.output).root == root) {
                return true;
            }
        }
        return false;
    };
    // Whether step j's inputs are all written by steps already placed.
    auto ready = [&](std::size_t j) {
        for (int v : steps[j].inputs) {
            for (std::size_t k = 0; k < j; ++k) {
                if (!placed[k] && writesRoot(steps[k], value(v).root)) {
                    return false;
                }
            }
        }
        return true;
    };
    for (std::size_t i = 0; i < steps.size(); ++i) {
        if (placed[i]) {
            continue;
        }
        Step& lead = steps[i]; // not placed while its siblings are chosen: none may read what it writes
        if (lead.kind == StepKind::Conv2d) {
            for (std::size_t j = i + 1; j < steps.size() && 1 + lead.siblings.size() < ops::kConv2dMaxInstances; ++j) {
                const Step& s = steps[j];
                ops::Conv2dConfig shapes = s.conv;
                shapes.weightSets = lead.conv.weightSets;
                if (placed[j] || s.kind != StepKind::Conv2d || !(shapes == lead.conv) ||
                    s.bias.empty() != lead.bias.empty() || !ready(j)) {
                    continue;
                }
                Step sib = std::move(steps[j]);
                placed[j] = true;
                sib.weightSet = lead.conv.weightSets;
                if (sib.weights == lead.weights && sib.bias == lead.bias) {
                    sib.weightSet = 0;
                }
                for (const Step& other : lead.siblings) {
                    if (sib.weights == other.weights && sib.bias == other.bias) {
                        sib.weightSet = other.weightSet;
                    }
                }
                if (sib.weightSet == lead.conv.weightSets) {
                    ++lead.conv.weightSets;
                }
                lead.siblings.push_back(std::move(sib));
            }
        }
        placed[i] = true;
        plan_.steps.push_back(std::move(lead));
    }
}

// The steps ordered by their depth in the graph, stably: a step comes after every step whose output storage it
// reads and every step that reads the storage it writes (steps that write parts of one root, the branches of a
// concatenation, need no order). Independent branches then interleave, the large-scale and small-scale layers
// of the towers, and one barrier serves a layer of each where the graph's order needed one per step: on lavapipe
// each barrier after a timestamp costs a wake-up of its rasterizer threads (the profiler's overhead), and GPUs
// can overlap the branches.
void Builder::scheduleByDepth() {
    const std::size_t n = plan_.steps.size();
    std::vector<std::set<int>> reads(n), writes(n);
    for (std::size_t i = 0; i < n; ++i) {
        auto add = [&](const Step& s) {
            for (int v : s.inputs) {
                reads[i].insert(value(v).root);
            }
            writes[i].insert(value(s.output).root);
        };
        add(plan_.steps[i]);
        for (const Step& sib : plan_.steps[i].siblings) {
            add(sib);
        }
    }
    auto meets = [](const std::set<int>& a, const std::set<int>& b) {
        for (int r : a) {
            if (b.count(r)) {
                return true;
            }
        }
        return false;
    };
    std::vector<std::size_t> depth(n, 0);
    for (std::size_t j = 0; j < n; ++j) {
        for (std::size_t i = 0; i < j; ++i) {
            if (meets(reads[j], writes[i]) || meets(writes[j], reads[i])) {
                depth[j] = std::max(depth[j], depth[i] + 1);
            }
        }
    }
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) {
        order[i] = i;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] < depth[b]; });
    std::vector<Step> steps;
    steps.reserve(n);
    for (std::size_t i : order) {
        steps.push_back(std::move(plan_.steps[i]));
        steps.back().depth = static_cast<std::uint32_t>(depth[i]);
    }
    plan_.steps = std::move(steps);
}

void Builder::computeLifetimes() {
    for (int s = 0; s < static_cast<int>(plan_.steps.size()); ++s) {
        auto touch = [&](int v) {
            Root& r = plan_.roots[value(v).root];
            r.firstStep = r.firstStep < 0 ? s : std::min(r.firstStep, s);
            r.lastStep = std::max(r.lastStep, s);
        };
        const Step& step = plan_.steps[s];
        for (int v : step.inputs) {
            touch(v);
        }
        touch(step.output);
        for (const Step& sib : step.siblings) {
            for (int v : sib.inputs) {
                touch(v);
            }
            touch(sib.output);
        }
    }
}

// Greedy placement, largest first, at the lowest offset that no root alive at the same time occupies.
void Builder::allocateArena() {
    std::vector<int> order;
    for (int i = 0; i < static_cast<int>(plan_.roots.size()); ++i) {
        const Root& r = plan_.roots[i];
        if (r.kind == RootKind::Arena && !r.merged && r.firstStep >= 0) {
            order.push_back(i);
        }
    }
    auto size = [&](int i) { return std::uint64_t(plan_.roots[i].perItem) * plan_.batch; };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return size(a) > size(b); });
    std::vector<int> placed;
    for (int i : order) {
        Root& r = plan_.roots[i];
        std::vector<std::pair<std::uint64_t, std::uint64_t>> busy;
        for (int j : placed) {
            const Root& o = plan_.roots[j];
            if (o.firstStep <= r.lastStep && r.firstStep <= o.lastStep) {
                busy.push_back({o.arenaOffset, o.arenaOffset + size(j)});
            }
        }
        std::sort(busy.begin(), busy.end());
        std::uint64_t offset = 0;
        for (const auto& [b, e] : busy) {
            if (offset + size(i) <= b) {
                break;
            }
            offset = std::max(offset, (e + kArenaAlignment - 1) / kArenaAlignment * kArenaAlignment);
        }
        r.arenaOffset = offset;
        plan_.arenaElements = std::max(plan_.arenaElements, offset + size(i));
        placed.push_back(i);
    }
}

} // namespace detail

std::string Step::label() const {
    std::string out = name;
    for (const Step& s : siblings) {
        out += " + " + s.name;
    }
    return out;
}

int Plan::find(const std::string& name) const {
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (values[i].name == name) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

Result<Plan> planNetwork(const graph::Graph& graph, std::uint32_t batch, bool mergeSiblings) {
    if (batch == 0 || batch > 65535) {
        return makeError(fmt::format("a batch of {} is out of range (1 to 65535)", batch));
    }
    return detail::Builder(graph, batch, mergeSiblings).run();
}

} // namespace vkface::plan
