#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::plan {

namespace detail {

namespace {
constexpr std::uint64_t kArenaAlignment = 16; // elements
} // namespace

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
        copy.kind = &opKind("concat");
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

// Steps of a kind that can share a dispatch (OpKind::shareDispatch: convolutions of the same shapes) whose
// inputs do not depend on each other become one step, at the place of the first: the later one moves up, which is safe
// when every step that writes its input's storage comes before that place (its output is written by it alone, into
// storage nothing reads before it). Siblings that use the same weights and bias share a weight set.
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
        if (lead.kind->shareDispatch) {
            std::uint32_t sets = 1;
            for (std::size_t j = i + 1; j < steps.size() && 1 + lead.siblings.size() < lead.kind->maxInstances; ++j) {
                const Step& s = steps[j];
                if (placed[j] || s.kind != lead.kind || !lead.kind->shareDispatch(lead, s) || !ready(j)) {
                    continue;
                }
                Step sib = std::move(steps[j]);
                placed[j] = true;
                sib.weightSet = sets;
                if (sib.weights == lead.weights && sib.bias == lead.bias) {
                    sib.weightSet = 0;
                }
                for (const Step& other : lead.siblings) {
                    if (sib.weights == other.weights && sib.bias == other.bias) {
                        sib.weightSet = other.weightSet;
                    }
                }
                if (sib.weightSet == sets) {
                    ++sets;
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

// A root lives from the first to the last step that touches it, widened to whole depths: Network::recordAll may
// record a depth's steps in another order than the plan's (those that need a barrier after the others), so two
// roots touched in one depth must never share storage, whichever step of it comes first.
void Builder::computeLifetimes() {
    const int n = static_cast<int>(plan_.steps.size());
    std::vector<int> depthFirst(n), depthLast(n);
    for (int s = 0; s < n; ++s) {
        depthFirst[s] = s > 0 && plan_.steps[s - 1].depth == plan_.steps[s].depth ? depthFirst[s - 1] : s;
    }
    for (int s = n - 1; s >= 0; --s) {
        depthLast[s] = s + 1 < n && plan_.steps[s + 1].depth == plan_.steps[s].depth ? depthLast[s + 1] : s;
    }
    for (int s = 0; s < n; ++s) {
        auto touch = [&](int v) {
            Root& r = plan_.roots[value(v).root];
            r.firstStep = r.firstStep < 0 ? depthFirst[s] : std::min(r.firstStep, depthFirst[s]);
            r.lastStep = std::max(r.lastStep, depthLast[s]);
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

std::uint32_t Step::weightSets() const {
    std::uint32_t sets = weightSet + 1;
    for (const Step& s : siblings) {
        sets = std::max(sets, s.weightSet + 1);
    }
    return sets;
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
