#include "tests/support/cpu_reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vkface::testing {

Reference conv2dReference(const ops::Conv2dConfig& c, std::uint32_t batch, std::span<const float> input,
                          std::span<const float> weights, std::span<const float> bias) {
    const std::uint32_t ho = c.outHeight(), wo = c.outWidth();
    Reference r;
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t o = 0; o < c.outChannels; ++o) {
            for (std::uint32_t y = 0; y < ho; ++y) {
                for (std::uint32_t x = 0; x < wo; ++x) {
                    double sum = bias.empty() ? 0.0 : bias[o];
                    double mag = std::abs(sum);
                    for (std::uint32_t i = 0; i < c.inChannels; ++i) {
                        for (std::uint32_t kh = 0; kh < c.kernelH; ++kh) {
                            for (std::uint32_t kw = 0; kw < c.kernelW; ++kw) {
                                const std::int64_t iy = std::int64_t(y) * c.strideH + kh * c.dilationH - c.padTop;
                                const std::int64_t ix = std::int64_t(x) * c.strideW + kw * c.dilationW - c.padLeft;
                                if (iy < 0 || ix < 0 || iy >= c.inHeight || ix >= c.inWidth) {
                                    continue;
                                }
                                const double v =
                                    input[((std::size_t(n) * c.inChannels + i) * c.inHeight + iy) * c.inWidth + ix];
                                const double w =
                                    weights[((std::size_t(o) * c.inChannels + i) * c.kernelH + kh) * c.kernelW + kw];
                                sum += v * w;
                                mag += std::abs(v * w);
                            }
                        }
                    }
                    if (c.relu) {
                        sum = std::max(sum, 0.0);
                    }
                    r.value.push_back(sum);
                    r.magnitude.push_back(std::max(mag, std::abs(sum)));
                }
            }
        }
    }
    if (!c.pooled()) {
        return r;
    }
    // The fused max pool: windows of poolH x poolW at that stride, floor mode; each output keeps the
    // magnitude of the value that won.
    Reference pooled;
    const std::uint32_t rh = c.resultHeight(), rw = c.resultWidth();
    for (std::uint32_t plane = 0; plane < batch * c.outChannels; ++plane) {
        for (std::uint32_t y = 0; y < rh; ++y) {
            for (std::uint32_t x = 0; x < rw; ++x) {
                std::size_t best = 0;
                double m = -std::numeric_limits<double>::infinity();
                for (std::uint32_t i = 0; i < c.poolH; ++i) {
                    for (std::uint32_t j = 0; j < c.poolW; ++j) {
                        const std::size_t at = (std::size_t(plane) * ho + y * c.poolH + i) * wo + x * c.poolW + j;
                        if (r.value[at] > m) {
                            m = r.value[at];
                            best = at;
                        }
                    }
                }
                pooled.value.push_back(m);
                pooled.magnitude.push_back(r.magnitude[best]);
            }
        }
    }
    return pooled;
}

Reference maxPool2dReference(const ops::MaxPool2dConfig& c, std::uint32_t batch, std::span<const float> input) {
    Reference r;
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t ch = 0; ch < c.channels; ++ch) {
            for (std::uint32_t y = 0; y < c.outHeight(); ++y) {
                for (std::uint32_t x = 0; x < c.outWidth(); ++x) {
                    double m = -std::numeric_limits<double>::infinity();
                    for (std::uint32_t kh = 0; kh < c.kernelH; ++kh) {
                        for (std::uint32_t kw = 0; kw < c.kernelW; ++kw) {
                            const std::int64_t iy = std::int64_t(y) * c.strideH + kh * c.dilationH - c.padTop;
                            const std::int64_t ix = std::int64_t(x) * c.strideW + kw * c.dilationW - c.padLeft;
                            if (iy < 0 || ix < 0 || iy >= c.inHeight || ix >= c.inWidth) {
                                continue;
                            }
                            const double v =
                                input[((std::size_t(n) * c.channels + ch) * c.inHeight + iy) * c.inWidth + ix];
                            if (std::isnan(v) || v > m) {
                                m = v;
                            }
                            if (std::isnan(m)) {
                                break;
                            }
                        }
                    }
                    r.value.push_back(m);
                    r.magnitude.push_back(std::abs(m));
                }
            }
        }
    }
    return r;
}

Reference fullyConnectedReference(std::uint32_t in, std::uint32_t out, bool relu, std::uint32_t batch,
                                  std::span<const float> input, std::span<const float> weights,
                                  std::span<const float> bias) {
    Reference r;
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t o = 0; o < out; ++o) {
            double sum = bias.empty() ? 0.0 : bias[o];
            double mag = std::abs(sum);
            for (std::uint32_t k = 0; k < in; ++k) {
                const double t = double(weights[std::size_t(o) * in + k]) * input[std::size_t(n) * in + k];
                sum += t;
                mag += std::abs(t);
            }
            if (relu) {
                sum = std::max(sum, 0.0);
            }
            r.value.push_back(sum);
            r.magnitude.push_back(std::max(mag, std::abs(sum)));
        }
    }
    return r;
}

namespace {

// RGB in [0, 255] at integer (x, y).
void pixelAt(const ops::FrameLayout& f, std::span<const std::uint8_t> bytes, std::int64_t x, std::int64_t y,
             double rgb[3]) {
    const std::size_t a = f.byteOffset + std::size_t(y) * f.stride() + std::size_t(x) * ops::bytesPerPixel(f.format);
    switch (f.format) {
    case ops::PixelFormat::Gray8:
        rgb[0] = rgb[1] = rgb[2] = bytes[a];
        break;
    case ops::PixelFormat::Rgb8:
    case ops::PixelFormat::Rgba8:
        rgb[0] = bytes[a], rgb[1] = bytes[a + 1], rgb[2] = bytes[a + 2];
        break;
    case ops::PixelFormat::Bgr8:
    case ops::PixelFormat::Bgra8:
        rgb[0] = bytes[a + 2], rgb[1] = bytes[a + 1], rgb[2] = bytes[a];
        break;
    }
}

// Source taps and weights along one axis for output index o, within [lo, hi]: bilinear with the sample
// position clamped, or a triangle of half-width max(scale, 1) renormalised over the taps inside.
std::vector<std::pair<std::int64_t, double>> taps(std::uint32_t o, double scale, std::int64_t lo, std::int64_t hi,
                                                  bool triangle) {
    std::vector<std::pair<std::int64_t, double>> out;
    const double center = lo + (o + 0.5) * scale - 0.5;
    if (!triangle) {
        const double c = std::clamp(center, double(lo), double(hi));
        const std::int64_t i = static_cast<std::int64_t>(std::floor(c));
        const double f = c - i;
        out.push_back({i, 1.0 - f});
        out.push_back({std::min(i + 1, hi), f});
        return out;
    }
    const double support = std::max(scale, 1.0);
    double total = 0;
    for (std::int64_t i = lo; i <= hi; ++i) {
        const double w = std::max(0.0, 1.0 - std::abs(i - center) / support);
        if (w > 0) {
            out.push_back({i, w});
            total += w;
        }
    }
    for (auto& t : out) {
        t.second /= total;
    }
    return out;
}

} // namespace

Reference preprocessReference(const ops::PreprocessConfig& c, const ops::FrameLayout& frame, const ops::Crop& crop,
                              const ops::Normalization& norm, std::span<const std::uint8_t> bytes) {
    const bool whole = crop.width == 0;
    const std::int64_t x0 = whole ? 0 : crop.x, y0 = whole ? 0 : crop.y;
    const std::int64_t cw = whole ? frame.width : crop.width, ch = whole ? frame.height : crop.height;
    const double sx = double(cw) / c.outWidth, sy = double(ch) / c.outHeight;
    // With a separate filter per axis, a 2-D sample is the product of the axis weights.
    std::vector<double> planes(std::size_t(3) * c.outWidth * c.outHeight);
    const std::size_t plane = std::size_t(c.outWidth) * c.outHeight;
    for (std::uint32_t oy = 0; oy < c.outHeight; ++oy) {
        for (std::uint32_t ox = 0; ox < c.outWidth; ++ox) {
            // Antialiasing filters both axes with triangles once either axis shrinks.
            const bool aa = c.antialias && (sx > 1.0 || sy > 1.0);
            const auto tx = taps(ox, sx, x0, x0 + cw - 1, aa);
            const auto tyy = taps(oy, sy, y0, y0 + ch - 1, aa);
            double rgb[3] = {0, 0, 0};
            for (const auto& [iy, wy] : tyy) {
                for (const auto& [ix, wx] : tx) {
                    double p[3];
                    pixelAt(frame, bytes, ix, iy, p);
                    for (int k = 0; k < 3; ++k) {
                        rgb[k] += wx * wy * p[k];
                    }
                }
            }
            const std::size_t i = std::size_t(oy) * c.outWidth + ox;
            for (int k = 0; k < 3; ++k) {
                planes[k * plane + i] = rgb[k];
            }
        }
    }
    Reference r;
    const int channels = static_cast<int>(c.outChannels);
    for (int k = 0; k < channels; ++k) {
        for (std::size_t i = 0; i < plane; ++i) {
            double v;
            if (channels == 1) {
                v = frame.format == ops::PixelFormat::Gray8
                        ? planes[i]
                        : 0.299 * planes[i] + 0.587 * planes[plane + i] + 0.114 * planes[2 * plane + i];
            } else {
                v = planes[k * plane + i];
            }
            const double out = (v / 255.0 - norm.mean[k]) / norm.std[k];
            r.value.push_back(out);
            // Error is judged against the input's scale: a full-range pixel, normalised.
            r.magnitude.push_back(std::max(std::abs(out), 1.0 / norm.std[k]));
        }
    }
    return r;
}

} // namespace vkface::testing
