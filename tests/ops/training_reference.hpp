// Double-precision CPU forward and backward passes of the training ops, written from the definitions, and a
// central finite-difference check of each backward against its own forward. A backward reference returns
// values and magnitudes (the sum of |terms| of each output) for compare() (tests/support/reference.hpp).
#pragma once

#include "engine/ops/conv2d.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "tests/support/reference.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <span>
#include <vector>

namespace vkface::testing {

inline std::vector<double> toDouble(std::span<const float> v) {
    return {v.begin(), v.end()};
}

inline Reference withMagnitudes(std::vector<double> value, std::vector<double> magnitude) {
    return Reference{std::move(value), std::move(magnitude)};
}

// Central differences of f at p, coordinate by coordinate (f's own rounding is far below h^2 in double).
inline std::vector<double> numericGradient(const std::function<double(std::span<const double>)>& f,
                                           std::vector<double> p, double h = 1e-6) {
    std::vector<double> g(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double keep = p[i];
        p[i] = keep + h;
        const double up = f(p);
        p[i] = keep - h;
        const double down = f(p);
        p[i] = keep;
        g[i] = (up - down) / (2 * h);
    }
    return g;
}

// The largest relative difference between an analytic and a numeric gradient, each element against the
// larger of the two, floored at 1e-6 of the gradient's largest element (where both are next to zero, as a
// ReLU's gradient is, the difference is the finite difference's own error).
inline double gradientError(std::span<const double> analytic, std::span<const double> numeric) {
    double largest = 0;
    for (double v : numeric) {
        largest = std::max(largest, std::abs(v));
    }
    double worst = 0;
    for (std::size_t i = 0; i < analytic.size(); ++i) {
        const double scale = std::max({std::abs(analytic[i]), std::abs(numeric[i]), 1e-6 * largest, 1e-300});
        worst = std::max(worst, std::abs(analytic[i] - numeric[i]) / scale);
    }
    return analytic.size() == numeric.size() ? worst : std::numeric_limits<double>::infinity();
}

inline double dot(std::span<const double> a, std::span<const double> b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        s += a[i] * b[i];
    }
    return s;
}

// ---- convolution (no dilation, no pool, no activation) ----

struct ConvTaps {
    const ops::Conv2dConfig& c;
    // Calls f(outputIndex, inputIndex, weightIndex) for every (output, tap) that reads an input element.
    template <class F>
    void each(std::uint32_t batch, F&& f) const {
        const std::uint32_t ho = c.outHeight(), wo = c.outWidth();
        for (std::uint32_t n = 0; n < batch; ++n) {
            for (std::uint32_t co = 0; co < c.outChannels; ++co) {
                for (std::uint32_t oy = 0; oy < ho; ++oy) {
                    for (std::uint32_t ox = 0; ox < wo; ++ox) {
                        const std::size_t o = ((std::size_t(n) * c.outChannels + co) * ho + oy) * wo + ox;
                        for (std::uint32_t ci = 0; ci < c.inChannels; ++ci) {
                            for (std::uint32_t kh = 0; kh < c.kernelH; ++kh) {
                                const int y = int(oy * c.strideH + kh) - int(c.padTop);
                                if (y < 0 || y >= int(c.inHeight)) {
                                    continue;
                                }
                                for (std::uint32_t kw = 0; kw < c.kernelW; ++kw) {
                                    const int x = int(ox * c.strideW + kw) - int(c.padLeft);
                                    if (x < 0 || x >= int(c.inWidth)) {
                                        continue;
                                    }
                                    const std::size_t i =
                                        ((std::size_t(n) * c.inChannels + ci) * c.inHeight + y) * c.inWidth + x;
                                    const std::size_t w =
                                        ((std::size_t(co) * c.inChannels + ci) * c.kernelH + kh) * c.kernelW + kw;
                                    f(o, i, w);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
};

inline std::vector<double> convForward(const ops::Conv2dConfig& c, std::uint32_t batch, std::span<const double> x,
                                       std::span<const double> w, std::span<const double> b) {
    const std::size_t plane = std::size_t(c.outHeight()) * c.outWidth();
    std::vector<double> y(batch * c.outChannels * plane);
    for (std::size_t o = 0; o < y.size(); ++o) {
        y[o] = b[(o / plane) % c.outChannels];
    }
    ConvTaps{c}.each(batch, [&](std::size_t o, std::size_t i, std::size_t k) { y[o] += w[k] * x[i]; });
    return y;
}

struct ConvGradients {
    Reference dx, dw, db;
};

inline ConvGradients convBackward(const ops::Conv2dConfig& c, std::uint32_t batch, std::span<const double> x,
                                  std::span<const double> w, std::span<const double> dy) {
    ConvGradients g;
    g.dx = withMagnitudes(std::vector<double>(x.size()), std::vector<double>(x.size()));
    g.dw = withMagnitudes(std::vector<double>(w.size()), std::vector<double>(w.size()));
    g.db = withMagnitudes(std::vector<double>(c.outChannels), std::vector<double>(c.outChannels));
    ConvTaps{c}.each(batch, [&](std::size_t o, std::size_t i, std::size_t k) {
        g.dx.value[i] += w[k] * dy[o];
        g.dx.magnitude[i] += std::abs(w[k] * dy[o]);
        g.dw.value[k] += x[i] * dy[o];
        g.dw.magnitude[k] += std::abs(x[i] * dy[o]);
    });
    const std::size_t plane = std::size_t(c.outHeight()) * c.outWidth();
    for (std::size_t o = 0; o < dy.size(); ++o) {
        g.db.value[(o / plane) % c.outChannels] += dy[o];
        g.db.magnitude[(o / plane) % c.outChannels] += std::abs(dy[o]);
    }
    return g;
}

// ---- fully connected: y[n][o] = sum_i W[o][i] x[n][i] + b[o] ----

inline std::vector<double> fcForward(std::uint32_t in, std::uint32_t out, std::uint32_t batch,
                                     std::span<const double> x, std::span<const double> w, std::span<const double> b) {
    std::vector<double> y(std::size_t(batch) * out);
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t o = 0; o < out; ++o) {
            double s = b[o];
            for (std::uint32_t i = 0; i < in; ++i) {
                s += w[std::size_t(o) * in + i] * x[std::size_t(n) * in + i];
            }
            y[std::size_t(n) * out + o] = s;
        }
    }
    return y;
}

struct FcGradients {
    Reference dx, dw, db;
};

inline FcGradients fcBackward(std::uint32_t in, std::uint32_t out, std::uint32_t batch, std::span<const double> x,
                              std::span<const double> w, std::span<const double> dy) {
    FcGradients g;
    g.dx = withMagnitudes(std::vector<double>(x.size()), std::vector<double>(x.size()));
    g.dw = withMagnitudes(std::vector<double>(w.size()), std::vector<double>(w.size()));
    g.db = withMagnitudes(std::vector<double>(out), std::vector<double>(out));
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t o = 0; o < out; ++o) {
            const double d = dy[std::size_t(n) * out + o];
            g.db.value[o] += d;
            g.db.magnitude[o] += std::abs(d);
            for (std::uint32_t i = 0; i < in; ++i) {
                const std::size_t xi = std::size_t(n) * in + i, wi = std::size_t(o) * in + i;
                g.dx.value[xi] += w[wi] * d;
                g.dx.magnitude[xi] += std::abs(w[wi] * d);
                g.dw.value[wi] += x[xi] * d;
                g.dw.magnitude[wi] += std::abs(x[xi] * d);
            }
        }
    }
    return g;
}

// ---- max pooling: the forward's first maximum in window order takes the gradient ----

// For each output, the index of the input element it takes (ONNX MaxPool; padded positions never win).
inline std::vector<std::size_t> maxPoolArgmax(const ops::MaxPool2dConfig& c, std::uint32_t batch,
                                              std::span<const double> x) {
    const std::uint32_t ho = c.outHeight(), wo = c.outWidth();
    std::vector<std::size_t> arg;
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t ch = 0; ch < c.channels; ++ch) {
            for (std::uint32_t oy = 0; oy < ho; ++oy) {
                for (std::uint32_t ox = 0; ox < wo; ++ox) {
                    std::size_t best = 0;
                    double m = -std::numeric_limits<double>::infinity();
                    bool any = false;
                    for (std::uint32_t kh = 0; kh < c.kernelH; ++kh) {
                        const int y = int(oy * c.strideH + kh * c.dilationH) - int(c.padTop);
                        for (std::uint32_t kw = 0; kw < c.kernelW; ++kw) {
                            const int xx = int(ox * c.strideW + kw * c.dilationW) - int(c.padLeft);
                            if (y < 0 || y >= int(c.inHeight) || xx < 0 || xx >= int(c.inWidth)) {
                                continue;
                            }
                            const std::size_t i =
                                ((std::size_t(n) * c.channels + ch) * c.inHeight + y) * c.inWidth + xx;
                            if (!any || x[i] > m) {
                                m = x[i];
                                best = i;
                                any = true;
                            }
                        }
                    }
                    arg.push_back(best);
                }
            }
        }
    }
    return arg;
}

inline std::vector<double> maxPoolForward(const ops::MaxPool2dConfig& c, std::uint32_t batch,
                                          std::span<const double> x) {
    std::vector<double> y;
    for (std::size_t i : maxPoolArgmax(c, batch, x)) {
        y.push_back(x[i]);
    }
    return y;
}

inline Reference maxPoolBackward(const ops::MaxPool2dConfig& c, std::uint32_t batch, std::span<const double> x,
                                 std::span<const double> dy) {
    Reference g = withMagnitudes(std::vector<double>(x.size()), std::vector<double>(x.size()));
    const std::vector<std::size_t> arg = maxPoolArgmax(c, batch, x);
    for (std::size_t o = 0; o < arg.size(); ++o) {
        g.value[arg[o]] += dy[o];
        g.magnitude[arg[o]] += std::abs(dy[o]);
    }
    return g;
}

// ---- activations and losses ----

inline double sigmoid(double z) {
    return 1.0 / (1.0 + std::exp(-z));
}

// The mean L2 (MSE) or logistic (binary cross-entropy with logits) loss of p against t.
inline double lossValue(bool logistic, std::span<const double> p, std::span<const double> t) {
    double s = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (logistic) {
            s += std::max(p[i], 0.0) - p[i] * t[i] + std::log1p(std::exp(-std::abs(p[i])));
        } else {
            s += (p[i] - t[i]) * (p[i] - t[i]);
        }
    }
    return s / double(p.size());
}

inline std::vector<double> lossGradient(bool logistic, std::span<const double> p, std::span<const double> t) {
    std::vector<double> g(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        g[i] = (logistic ? sigmoid(p[i]) - t[i] : 2.0 * (p[i] - t[i])) / double(p.size());
    }
    return g;
}

} // namespace vkface::testing
