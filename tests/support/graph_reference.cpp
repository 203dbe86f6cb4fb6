#include "tests/support/graph_reference.hpp"

#include "core/check.hpp"
#include "tests/support/cpu_reference.hpp"

#include <cmath>
#include <numeric>

namespace vkface::testing {

namespace {

struct T {
    std::vector<std::int64_t> dims;
    std::vector<double> v, m; // values and magnitudes
};

std::uint64_t count(const std::vector<std::int64_t>& d) {
    return std::accumulate(d.begin(), d.end(), std::uint64_t(1), [](std::uint64_t a, std::int64_t b) { return a * b; });
}

std::vector<std::int64_t> ints(const graph::Node& n, const char* a, std::vector<std::int64_t> f) {
    return n.getInts(a, std::move(f)).value();
}

T constantTensor(const graph::TensorData& d) {
    T t;
    t.dims = d.dims;
    for (float x : d.values) {
        t.v.push_back(x);
        t.m.push_back(std::abs(x));
    }
    return t;
}

} // namespace

std::map<std::string, Reference> runGraphReference(const graph::Graph& g, std::uint32_t batch,
                                                   const std::map<std::string, std::vector<float>>& inputs) {
    std::map<std::string, T> env;
    for (const graph::ValueInfo& in : g.inputs) {
        T t;
        t.dims = in.dims;
        t.dims[0] = batch;
        for (float x : inputs.at(in.name)) {
            t.v.push_back(x);
            t.m.push_back(std::abs(x));
        }
        VKFACE_CHECK(t.v.size() == count(t.dims));
        env[in.name] = std::move(t);
    }
    auto get = [&](const std::string& name) -> T {
        auto it = env.find(name);
        if (it != env.end()) {
            return it->second;
        }
        return constantTensor(g.initializers.at(name));
    };
    for (const graph::Node& n : g.nodes) {
        T out;
        const T x = get(n.inputs[0]);
        if (n.op == "Conv") {
            const auto& w = g.initializers.at(n.inputs[1]);
            ops::Conv2dConfig c;
            c.inChannels = std::uint32_t(x.dims[1]), c.inHeight = std::uint32_t(x.dims[2]);
            c.inWidth = std::uint32_t(x.dims[3]), c.outChannels = std::uint32_t(w.dims[0]);
            c.kernelH = std::uint32_t(w.dims[2]), c.kernelW = std::uint32_t(w.dims[3]);
            const auto s = ints(n, "strides", {1, 1}), d = ints(n, "dilations", {1, 1}),
                       p = ints(n, "pads", {0, 0, 0, 0});
            c.strideH = std::uint32_t(s[0]), c.strideW = std::uint32_t(s[1]);
            c.dilationH = std::uint32_t(d[0]), c.dilationW = std::uint32_t(d[1]);
            c.padTop = std::uint32_t(p[0]), c.padLeft = std::uint32_t(p[1]);
            c.padBottom = std::uint32_t(p[2]), c.padRight = std::uint32_t(p[3]);
            std::vector<float> xf(x.v.begin(), x.v.end());
            const std::vector<float> none;
            const std::vector<float>& bias = n.inputs.size() > 2 ? g.initializers.at(n.inputs[2]).values : none;
            Reference r = conv2dReference(c, batch, xf, w.values, bias);
            // The magnitude propagates through the layer: the same convolution of the input magnitudes with |w|.
            std::vector<float> xm(x.m.begin(), x.m.end()), wm(w.values), bm(bias);
            for (float& v : wm) {
                v = std::abs(v);
            }
            for (float& v : bm) {
                v = std::abs(v);
            }
            c.relu = false;
            Reference rm = conv2dReference(c, batch, xm, wm, bm);
            out.dims = {batch, c.outChannels, c.outHeight(), c.outWidth()};
            out.v = r.value;
            out.m = rm.value;
        } else if (n.op == "MaxPool") {
            ops::MaxPool2dConfig c;
            const auto k = ints(n, "kernel_shape", {}), s = ints(n, "strides", {1, 1}),
                       p = ints(n, "pads", {0, 0, 0, 0});
            c.channels = std::uint32_t(x.dims[1]), c.inHeight = std::uint32_t(x.dims[2]);
            c.inWidth = std::uint32_t(x.dims[3]);
            c.kernelH = std::uint32_t(k[0]), c.kernelW = std::uint32_t(k[1]);
            c.strideH = std::uint32_t(s[0]), c.strideW = std::uint32_t(s[1]);
            c.padTop = std::uint32_t(p[0]), c.padLeft = std::uint32_t(p[1]);
            c.padBottom = std::uint32_t(p[2]), c.padRight = std::uint32_t(p[3]);
            c.ceilMode = n.getInt("ceil_mode", 0).value() != 0;
            std::vector<float> xf(x.v.begin(), x.v.end()), xm(x.m.begin(), x.m.end());
            out.dims = {batch, c.channels, c.outHeight(), c.outWidth()};
            out.v = maxPool2dReference(c, batch, xf).value;
            out.m = maxPool2dReference(c, batch, xm).value; // the largest magnitude in each window
        } else if (n.op == "Gemm" || n.op == "MatMul") {
            const auto& w = g.initializers.at(n.inputs[1]);
            const bool transB = n.op == "Gemm" && n.getInt("transB", 0).value();
            const float alpha = n.op == "Gemm" ? n.getFloat("alpha", 1.0f).value() : 1.0f;
            const float beta = n.op == "Gemm" ? n.getFloat("beta", 1.0f).value() : 1.0f;
            const std::int64_t k = x.dims[1], o = transB ? w.dims[0] : w.dims[1];
            const graph::TensorData* c =
                n.op == "Gemm" && n.inputs.size() > 2 ? &g.initializers.at(n.inputs[2]) : nullptr;
            out.dims = {batch, o};
            for (std::uint32_t b = 0; b < batch; ++b) {
                for (std::int64_t j = 0; j < o; ++j) {
                    double sum = c ? beta * c->values[c->values.size() == 1 ? 0 : j] : 0.0;
                    double mag = std::abs(sum);
                    for (std::int64_t i = 0; i < k; ++i) {
                        const double wv = transB ? w.values[j * k + i] : w.values[i * o + j];
                        sum += alpha * wv * x.v[b * k + i];
                        mag += std::abs(alpha * wv) * x.m[b * k + i];
                    }
                    out.v.push_back(sum);
                    out.m.push_back(mag);
                }
            }
        } else if (n.op == "Add" || n.op == "Mul") {
            const T y = get(n.inputs[1]);
            const T& a = count(x.dims) >= count(y.dims) ? x : y;
            const T& b = count(x.dims) >= count(y.dims) ? y : x;
            out.dims = a.dims;
            const std::uint64_t total = count(a.dims), per = total / std::uint64_t(a.dims[0]);
            const std::uint64_t nb = count(b.dims);
            for (std::uint64_t i = 0; i < total; ++i) {
                // b: one value, one item, one per batch item, or the same shape.
                const std::uint64_t bi = nb == 1 ? 0 : nb == per ? i % per : nb == total ? i : i / per;
                const double r = n.op == "Add" ? a.v[i] + b.v[bi] : a.v[i] * b.v[bi];
                out.v.push_back(r);
                out.m.push_back(n.op == "Add" ? a.m[i] + b.m[bi] : a.m[i] * b.m[bi]);
            }
        } else if (n.op == "Relu" || n.op == "Sigmoid") {
            out = x;
            for (std::size_t i = 0; i < out.v.size(); ++i) {
                if (n.op == "Relu") {
                    out.v[i] = std::max(out.v[i], 0.0);
                } else {
                    // The sigmoid's slope is at most 1/4, so an input error shrinks at least that much.
                    out.v[i] = 1.0 / (1.0 + std::exp(-out.v[i]));
                    out.m[i] = std::max(std::abs(out.v[i]), 0.25 * out.m[i]);
                }
            }
        } else if (n.op == "Flatten") {
            out = x;
            out.dims = {x.dims[0], std::int64_t(count(x.dims) / std::uint64_t(x.dims[0]))};
        } else if (n.op == "Reshape") {
            out = x;
            const auto& shape = g.initializers.at(n.inputs[1]).ints;
            out.dims.clear();
            std::int64_t infer = -1, known = 1;
            for (std::size_t i = 0; i < shape.size(); ++i) {
                const std::int64_t v = shape[i] == 0 ? x.dims[i] : shape[i];
                if (v == -1) {
                    infer = std::int64_t(i);
                } else {
                    known *= v;
                }
                out.dims.push_back(v);
            }
            if (infer >= 0) {
                out.dims[infer] = std::int64_t(count(x.dims)) / known;
            }
        } else if (n.op == "Identity" || n.op == "Dropout") { // Dropout is the identity at inference
            out = x;
        } else if (n.op == "Concat") {
            std::vector<T> parts;
            for (const std::string& in : n.inputs) {
                parts.push_back(get(in));
            }
            out.dims = parts[0].dims;
            out.dims[1] = 0;
            for (const T& p : parts) {
                out.dims[1] += p.dims[1];
            }
            for (std::uint32_t b = 0; b < batch; ++b) {
                for (const T& p : parts) {
                    const std::uint64_t per = count(p.dims) / batch;
                    out.v.insert(out.v.end(), p.v.begin() + b * per, p.v.begin() + (b + 1) * per);
                    out.m.insert(out.m.end(), p.m.begin() + b * per, p.m.begin() + (b + 1) * per);
                }
            }
        } else {
            VKFACE_CHECK_MSG(false, n.op.c_str());
        }
        env[n.outputs[0]] = std::move(out);
    }
    std::map<std::string, Reference> result;
    for (const graph::ValueInfo& o : g.outputs) {
        const T& t = env.at(o.name);
        Reference r;
        r.value = t.v;
        r.magnitude.resize(t.v.size());
        for (std::size_t i = 0; i < t.v.size(); ++i) {
            r.magnitude[i] = std::max(t.m[i], std::abs(t.v[i]));
        }
        result[o.name] = std::move(r);
    }
    return result;
}

} // namespace vkface::testing
