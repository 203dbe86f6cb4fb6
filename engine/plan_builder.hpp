// The planner's working state: plan_lowering.cpp hands each node to the op kind that lowers it (engine/layers/,
// through the helpers below), plan_storage.cpp places graph outputs, merges sibling steps, orders the steps and
// places the intermediates in the arena. Internal to the engine.
#pragma once

#include "engine/network_plan.hpp"

#include <fmt/format.h>
#include <map>
#include <set>

namespace vkface::plan::detail {

using graph::Node;
using graph::TensorData;
using Dims = std::vector<std::int64_t>;

std::uint64_t product(const Dims& d, std::size_t from = 0);
std::string dimsText(const Dims& d);
Error nodeError(const Node& n, const std::string& what);

// A 2-D window of a Conv or MaxPool node: kernel, strides, dilations and padding (auto_pad resolved for an
// input of inH x inW).
struct Window {
    std::uint32_t kh, kw, sh = 1, sw = 1, dh = 1, dw = 1, pt = 0, pl = 0, pb = 0, pr = 0;
};
Result<Window> readWindow(const Node& n, std::uint32_t inH, std::uint32_t inW, Dims kernel);

class Builder {
public:
    Builder(const graph::Graph& g, std::uint32_t batch, bool mergeSiblings)
        : g_(g)
        , mergeSiblings_(mergeSiblings) {
        plan_.batch = batch;
    }

    Result<Plan> run() {
        for (const graph::ValueInfo& in : g_.inputs) {
            Dims d = in.dims;
            d[0] = plan_.batch;
            VKFACE_ASSIGN(int v, addValue(in.name, d, -1, 0));
            plan_.roots[plan_.values[v].root].kind = RootKind::Input;
            plan_.roots[plan_.values[v].root].io = plan_.inputValues.size();
            plan_.inputValues.push_back(v);
        }
        for (const graph::ValueInfo& out : g_.outputs) {
            ++uses_[out.name];
        }
        for (const Node& n : g_.nodes) {
            for (const std::string& in : n.inputs) {
                if (!in.empty()) {
                    ++uses_[in];
                }
            }
        }
        for (std::size_t i = 0; i < g_.nodes.size(); ++i) {
            const Node& n = g_.nodes[i];
            if (fusedAway_.count(n.name)) {
                continue;
            }
            VKFACE_TRY(lower(n));
        }
        VKFACE_TRY(placeOutputs());
        if (mergeSiblings_) {
            mergeSiblings();
        }
        scheduleByDepth();
        computeLifetimes();
        allocateArena();
        return std::move(plan_);
    }

    // For the op kinds' lowerings.
    const TensorData* initializer(const std::string& name) const {
        auto it = g_.initializers.find(name);
        return it == g_.initializers.end() ? nullptr : &it->second;
    }

    Result<int> addValue(const std::string& name, Dims dims, int root, std::uint32_t itemOffset) {
        if (dims.size() < 2 || dims.size() > 4) {
            return makeError(fmt::format("tensor '{}' has shape {}; vkface handles tensors of 2 to 4 dimensions "
                                         "(batch first)",
                                         name, dimsText(dims)));
        }
        for (std::int64_t d : dims) {
            if (d <= 0) {
                return makeError(
                    fmt::format("tensor '{}' has an empty or negative dimension {}", name, dimsText(dims)));
            }
        }
        if (product(dims) > (1ull << 31)) {
            return makeError(fmt::format("tensor '{}' of shape {} is too large", name, dimsText(dims)));
        }
        Value v;
        v.name = name;
        v.dims = dims;
        auto u = [](std::int64_t x) { return static_cast<std::uint32_t>(x); };
        if (dims.size() == 2) {
            v.shape = {u(dims[0]), u(dims[1]), 1, 1};
        } else if (dims.size() == 3) {
            v.shape = {u(dims[0]), u(dims[1]), 1, u(dims[2])};
        } else {
            v.shape = {u(dims[0]), u(dims[1]), u(dims[2]), u(dims[3])};
        }
        if (root < 0) {
            Root r;
            r.perItem = static_cast<std::uint32_t>(v.shape.perItem());
            plan_.roots.push_back(r);
            root = static_cast<int>(plan_.roots.size()) - 1;
        }
        v.root = root;
        v.itemOffset = itemOffset;
        plan_.values.push_back(std::move(v));
        ids_[name] = static_cast<int>(plan_.values.size()) - 1;
        return ids_[name];
    }

    Result<int> valueOf(const Node& n, std::size_t input) const {
        if (input >= n.inputs.size() || n.inputs[input].empty()) {
            return nodeError(n, fmt::format("input {} is missing", input));
        }
        auto it = ids_.find(n.inputs[input]);
        if (it == ids_.end()) {
            if (initializer(n.inputs[input])) {
                return nodeError(
                    n, fmt::format("input '{}' is a constant where vkface expects a computed tensor", n.inputs[input]));
            }
            return nodeError(n, fmt::format("input '{}' is not computed before this node", n.inputs[input]));
        }
        return it->second;
    }

    const Value& value(int id) const { return plan_.values[id]; }

    // The single consumer of `tensor` if it has exactly one and is not a graph output.
    const Node* soleConsumer(const std::string& tensor) const {
        auto it = uses_.find(tensor);
        if (it == uses_.end() || it->second != 1) {
            return nullptr;
        }
        std::vector<const Node*> c = g_.consumers(tensor);
        return c.size() == 1 ? c.front() : nullptr;
    }

    // Defines `node`'s output as the same storage as value `of`, reshaped.
    Result<void> alias(const Node& node, int of, Dims dims) {
        if (product(dims, 1) != plan_.values[of].shape.perItem()) {
            return nodeError(node, fmt::format("cannot view {} as {}", dimsText(value(of).dims), dimsText(dims)));
        }
        const int root = value(of).root;
        const std::uint32_t offset = value(of).itemOffset;
        VKFACE_ASSIGN([[maybe_unused]] int id, addValue(node.outputs[0], std::move(dims), root, offset));
        lowered_.insert(node.name);
        return {};
    }

    int pushStep(Step s) {
        plan_.steps.push_back(std::move(s));
        return static_cast<int>(plan_.steps.size()) - 1;
    }

    // Folds a following Relu into the step when the Relu is this tensor's only reader: whether it did (the kind
    // then applies it), and `outputName` becomes the Relu's output.
    bool fuseRelu(const std::string& tensor, Step& step, std::string& outputName) {
        const Node* next = soleConsumer(tensor);
        if (!next || next->op != "Relu") {
            return false;
        }
        step.fused += (step.fused.empty() ? "" : ",") + next->name;
        fusedAway_.insert(next->name);
        outputName = next->outputs[0];
        return true;
    }

    const graph::Graph& graph() const { return g_; }
    std::uint32_t batch() const { return plan_.batch; }
    const Root& root(int id) const { return plan_.roots[id]; }
    // Names the node's output `tensor` as value `id` too (a tensor fused away whose readers read the step's).
    void name(const std::string& tensor, int id) { ids_[tensor] = id; }
    void lowered(const Node& n) { lowered_.insert(n.name); }
    bool uses(const std::string& tensor) const { return uses_.count(tensor) > 0; }
    // `n` is folded into an earlier node's step: it is not lowered on its own.
    void fuse(const Node& n) { fusedAway_.insert(n.name); }
    std::vector<Value>& values() { return plan_.values; }
    Root& root(int id) { return plan_.roots[id]; }
    // The feature order a concatenation gave value `id` (Step::inputOrder), empty for the graph's.
    std::vector<std::uint32_t> featureOrder(int id) const {
        auto it = featureOrder_.find(id);
        return it == featureOrder_.end() ? std::vector<std::uint32_t>() : it->second;
    }
    void setFeatureOrder(int id, std::vector<std::uint32_t> order) { featureOrder_[id] = std::move(order); }

private:
    const graph::Graph& g_;
    bool mergeSiblings_;
    Plan plan_;
    std::map<std::string, int> ids_;
    std::map<std::string, int> uses_; // node inputs plus graph outputs reading each tensor
    std::set<std::string> fusedAway_;
    std::set<std::string> lowered_;
    // Values whose features are stored in another order than the graph's (a concatenation that puts its
    // equal-shaped inputs side by side for the fully connected layer that alone reads it): stored feature s holds
    // graph feature order[s].
    std::map<int, std::vector<std::uint32_t>> featureOrder_;

    Result<void> lower(const Node& n);
    Result<void> placeOutputs();
    void mergeSiblings();
    void scheduleByDepth();
    void computeLifetimes();
    void allocateArena();
};

} // namespace vkface::plan::detail
