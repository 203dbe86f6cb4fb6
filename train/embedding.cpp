#include "train/embedding.hpp"

#include "core/check.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vkface::train {

namespace {

// Row i of the conditional affinities p_j|i for squared distances d (row i of n), bisecting the precision
// beta until the row's entropy is log(perplexity).
void calibrateRow(const std::vector<double>& d, std::size_t n, std::size_t i, double perplexity, double* row) {
    const double target = std::log(perplexity);
    double beta = 1, lo = 0, hi = std::numeric_limits<double>::infinity();
    for (int step = 0; step < 100; ++step) {
        double sum = 0, weighted = 0;
        for (std::size_t j = 0; j < n; ++j) {
            row[j] = j == i ? 0 : std::exp(-d[i * n + j] * beta);
            sum += row[j];
            weighted += row[j] * d[i * n + j];
        }
        sum = std::max(sum, 1e-300);
        const double entropy = std::log(sum) + beta * weighted / sum;
        for (std::size_t j = 0; j < n; ++j) {
            row[j] /= sum;
        }
        if (std::abs(entropy - target) < 1e-5) {
            break;
        }
        if (entropy > target) {
            lo = beta;
            beta = std::isinf(hi) ? beta * 2 : (beta + hi) / 2;
        } else {
            hi = beta;
            beta = (beta + lo) / 2;
        }
    }
}

} // namespace

std::vector<float> tsne(std::span<const float> points, std::size_t dims, const TsneOptions& o) {
    VKFACE_CHECK(dims > 0 && points.size() % dims == 0);
    const std::size_t n = points.size() / dims;
    if (n < 2) {
        return std::vector<float>(n * 2, 0.0f);
    }
    std::vector<double> d(n * n);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = 0; j < n; ++j) {
            double s = 0;
            for (std::size_t k = 0; k < dims; ++k) {
                const double v = double(points[i * dims + k]) - points[j * dims + k];
                s += v * v;
            }
            d[i * n + j] = s;
        }
    }
    const double perplexity = std::min(o.perplexity, (static_cast<double>(n) - 1) / 3);
    std::vector<double> p(n * n);
    for (std::size_t i = 0; i < n; ++i) {
        calibrateRow(d, n, i, std::max(perplexity, 1.0), p.data() + i * n);
    }
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            const double s = std::max((p[i * n + j] + p[j * n + i]) / (2.0 * static_cast<double>(n)), 1e-12);
            p[i * n + j] = p[j * n + i] = s;
        }
    }
    // A fixed generator and our own normal deviates (Box-Muller), so the picture is the same everywhere.
    std::mt19937 rng(o.seed);
    auto uniform = [&] { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };
    std::vector<double> y(n * 2), velocity(n * 2, 0.0), gains(n * 2, 1.0), grad(n * 2), num(n * n);
    for (std::size_t i = 0; i < n * 2; ++i) {
        y[i] = 1e-4 * std::sqrt(-2 * std::log(uniform())) * std::cos(2 * M_PI * uniform());
    }
    const double rate = o.learningRate > 0 ? o.learningRate : std::max(static_cast<double>(n) / 48, 50.0);
    for (std::uint32_t it = 0; it < o.iterations; ++it) {
        const bool early = it < o.exaggerationIterations;
        const double exaggeration = early ? 12 : 1, momentum = early ? 0.5 : 0.8;
        double sum = 0;
        for (std::size_t i = 0; i < n; ++i) {
            num[i * n + i] = 0;
            for (std::size_t j = i + 1; j < n; ++j) {
                const double dx = y[2 * i] - y[2 * j], dy = y[2 * i + 1] - y[2 * j + 1];
                const double q = 1 / (1 + dx * dx + dy * dy);
                num[i * n + j] = num[j * n + i] = q;
                sum += 2 * q;
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            double gx = 0, gy = 0;
            for (std::size_t j = 0; j < n; ++j) {
                const double q = num[i * n + j];
                const double f = (exaggeration * p[i * n + j] - q / sum) * q;
                gx += f * (y[2 * i] - y[2 * j]);
                gy += f * (y[2 * i + 1] - y[2 * j + 1]);
            }
            grad[2 * i] = 4 * gx;
            grad[2 * i + 1] = 4 * gy;
        }
        for (std::size_t k = 0; k < n * 2; ++k) {
            // Gains grow where the gradient keeps changing sign against the motion, shrink where it agrees.
            gains[k] = (grad[k] > 0) != (velocity[k] > 0) ? gains[k] + 0.2 : std::max(gains[k] * 0.8, 0.01);
            velocity[k] = momentum * velocity[k] - rate * gains[k] * grad[k];
            y[k] += velocity[k];
        }
        for (int axis = 0; axis < 2; ++axis) {
            double mean = 0;
            for (std::size_t i = 0; i < n; ++i) {
                mean += y[2 * i + axis];
            }
            mean /= static_cast<double>(n);
            for (std::size_t i = 0; i < n; ++i) {
                y[2 * i + axis] -= mean;
            }
        }
    }
    return std::vector<float>(y.begin(), y.end());
}

std::vector<float> pca(std::span<const float> points, std::size_t dims) {
    VKFACE_CHECK(dims > 0 && points.size() % dims == 0);
    const int n = static_cast<int>(points.size() / dims);
    std::vector<float> out(static_cast<std::size_t>(n) * 2, 0.0f);
    if (n < 2) {
        return out;
    }
    const cv::Mat data(n, static_cast<int>(dims), CV_32F, const_cast<float*>(points.data()));
    const cv::PCA analysis(data, cv::Mat(), cv::PCA::DATA_AS_ROW, std::min(2, static_cast<int>(dims)));
    const cv::Mat projected = analysis.project(data);
    for (int i = 0; i < n; ++i) {
        for (int c = 0; c < projected.cols; ++c) {
            out[static_cast<std::size_t>(i) * 2 + c] = projected.at<float>(i, c);
        }
    }
    return out;
}

} // namespace vkface::train
