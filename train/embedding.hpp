// 2-D embeddings of predicted weight vectors, for the paper's Figure 18.
//
// tsne(): exact t-SNE (van der Maaten and Hinton, 2008): Gaussian affinities calibrated per point to the
// perplexity by bisection, symmetrised; Student-t affinities in the plane; gradient descent with momentum,
// per-coordinate gains and early exaggeration. O(n^2) per iteration, so for up to a few thousand points
// (Debian packages no C++ t-SNE library). Deterministic for a seed.
// pca(): the first two principal components (cv::PCA), for when a linear picture is wanted.
// Points are row-major, n x dims; results n x 2.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace vkface::train {

struct TsneOptions {
    double perplexity = 30;
    std::uint32_t iterations = 1000;
    std::uint32_t exaggerationIterations = 250; // with affinities x12 and momentum 0.5, then 0.8
    double learningRate = 0;                    // 0: max(n / 48, 50), which suits small and large n alike
    std::uint32_t seed = 1;
};

std::vector<float> tsne(std::span<const float> points, std::size_t dims, const TsneOptions& options = {});
std::vector<float> pca(std::span<const float> points, std::size_t dims);

} // namespace vkface::train
