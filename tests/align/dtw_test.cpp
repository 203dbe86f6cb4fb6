#include "align/dtw.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace vkface::align {
namespace {

FeatureMatrix randomFeatures(std::size_t rows, std::size_t dims, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    FeatureMatrix m{rows, dims, std::vector<float>(rows * dims)};
    for (float& v : m.data) {
        v = u(rng);
    }
    normalizeRows(m);
    return m;
}

// A smooth random trajectory, sampled along `warp` (frame k of the result is trajectory time warp(k)).
template <class Warp>
FeatureMatrix trajectory(std::size_t rows, std::size_t dims, Warp warp) {
    FeatureMatrix m{rows, dims, std::vector<float>(rows * dims)};
    for (std::size_t i = 0; i < rows; ++i) {
        const double t = warp(static_cast<double>(i));
        for (std::size_t k = 0; k < dims; ++k) {
            m.row(i)[k] = static_cast<float>(1.5 + std::sin(0.013 * t * static_cast<double>(k + 1) + 0.7 * k) +
                                             0.5 * std::cos(0.031 * t + 1.3 * static_cast<double>(k)));
        }
    }
    normalizeRows(m);
    return m;
}

// Textbook DTW in double precision over the whole matrix: the cost the optimized search must reproduce.
double referenceCost(const FeatureMatrix& a, const FeatureMatrix& b, double w) {
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<std::vector<double>> D(a.rows, std::vector<double>(b.rows, inf));
    for (std::size_t i = 0; i < a.rows; ++i) {
        for (std::size_t j = 0; j < b.rows; ++j) {
            double dot = 0;
            for (std::size_t k = 0; k < a.dims; ++k) {
                dot += static_cast<double>(a.row(i)[k]) * b.row(j)[k];
            }
            const double d = std::max(0.0, 1.0 - dot);
            if (i == 0 && j == 0) {
                D[i][j] = d;
                continue;
            }
            double best = inf;
            if (i > 0) {
                best = std::min(best, D[i - 1][j] + d);
            }
            if (j > 0) {
                best = std::min(best, D[i][j - 1] + d);
            }
            if (i > 0 && j > 0) {
                best = std::min(best, D[i - 1][j - 1] + w * d);
            }
            D[i][j] = best;
        }
    }
    return D[a.rows - 1][b.rows - 1];
}

// The cost of a path, recomputed from the features, after checking each step is one of the three.
double pathCost(const std::vector<PathPoint>& path, const FeatureMatrix& a, const FeatureMatrix& b, double w) {
    EXPECT_EQ(path.front().row, 0u);
    EXPECT_EQ(path.front().column, 0u);
    EXPECT_EQ(path.back().row, a.rows - 1);
    EXPECT_EQ(path.back().column, b.rows - 1);
    double cost = 0;
    for (std::size_t k = 0; k < path.size(); ++k) {
        double dot = 0;
        for (std::size_t d = 0; d < a.dims; ++d) {
            dot += static_cast<double>(a.row(path[k].row)[d]) * b.row(path[k].column)[d];
        }
        const double local = std::max(0.0, 1.0 - dot);
        if (k == 0) {
            cost += local;
            continue;
        }
        const std::uint32_t di = path[k].row - path[k - 1].row;
        const std::uint32_t dj = path[k].column - path[k - 1].column;
        EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1))
            << "step " << k << " is (" << di << ", " << dj << ")";
        cost += (di == 1 && dj == 1 ? w : 1.0) * local;
    }
    return cost;
}

struct Shape {
    std::size_t rows, columns, dims;
};

class DtwMatchesReference : public ::testing::TestWithParam<Shape> {};

TEST_P(DtwMatchesReference, FullSearchFindsTheMinimumCostPath) {
    const Shape s = GetParam();
    const FeatureMatrix a = randomFeatures(s.rows, s.dims, 11);
    const FeatureMatrix b = randomFeatures(s.columns, s.dims, 23);
    for (double w : {1.0, 2.0}) {
        const DtwResult r = dtwInWindow(a, b, fullWindow(a.rows, b.rows), w);
        const double expected = referenceCost(a, b, w);
        EXPECT_NEAR(r.cost, expected, 1e-4 * expected) << "diagonal weight " << w;
        EXPECT_NEAR(pathCost(r.path, a, b, w), expected, 1e-4 * expected);
        EXPECT_EQ(r.cells, a.rows * b.rows);
        EXPECT_GE(r.path.size(), std::max(a.rows, b.rows));
        EXPECT_LE(r.path.size(), a.rows + b.rows - 1);
    }
}

INSTANTIATE_TEST_SUITE_P(OddShapes, DtwMatchesReference,
                         ::testing::Values(Shape{1, 1, 3}, Shape{1, 13, 5}, Shape{13, 1, 5}, Shape{13, 17, 7},
                                           Shape{127, 61, 33}, Shape{45, 130, 129}));

TEST(Dtw, IdenticalSequencesFollowTheDiagonalAtZeroCost) {
    const FeatureMatrix a = trajectory(97, 16, [](double t) { return t; });
    const DtwResult r = dtwInWindow(a, a, fullWindow(a.rows, a.rows), 1.0);
    ASSERT_EQ(r.path.size(), a.rows);
    for (std::size_t k = 0; k < r.path.size(); ++k) {
        EXPECT_EQ(r.path[k].row, k);
        EXPECT_EQ(r.path[k].column, k);
    }
    EXPECT_NEAR(r.cost, 0.0, 1e-4);
}

TEST(Dtw, RecoversAKnownWarp) {
    // b is a sampled at a quarter faster pace: b_j ≈ a_{1.25 j}.
    const FeatureMatrix a = trajectory(500, 24, [](double t) { return t; });
    const FeatureMatrix b = trajectory(400, 24, [](double t) { return 1.25 * t; });
    const DtwResult r = dtwInWindow(a, b, fullWindow(a.rows, b.rows), 1.0);
    double worst = 0;
    for (const PathPoint& p : r.path) {
        worst = std::max(worst, std::abs(static_cast<double>(p.row) - 1.25 * p.column));
    }
    EXPECT_LE(worst, 2.0);
}

TEST(SearchWindow, BandIsValidAndBounded) {
    for (auto [rows, columns, radius] : {std::tuple{100u, 100u, 5u}, {50u, 200u, 3u}, {200u, 50u, 2u}, {1u, 9u, 1u}}) {
        const SearchWindow w = sakoeChibaBand(rows, columns, radius);
        ASSERT_TRUE(w.valid()) << rows << "x" << columns << " radius " << radius;
        EXPECT_LT(w.cells(), rows * columns + 1);
    }
    const SearchWindow narrow = sakoeChibaBand(1000, 1000, 10);
    EXPECT_LE(narrow.cells(), 1000u * 21u);
}

TEST(SearchWindow, InvalidWindowsAreRecognized) {
    SearchWindow w = fullWindow(4, 4);
    EXPECT_TRUE(w.valid());
    w.begin[2] = 3;
    w.begin[3] = 2; // begin decreases
    EXPECT_FALSE(w.valid());
    SearchWindow gap = fullWindow(3, 10);
    gap.end[0] = 2;
    gap.begin[1] = 5; // rows 0 and 1 do not touch
    EXPECT_FALSE(gap.valid());
}

TEST(Dtw, BandedSearchMatchesFullSearchWhenThePathFitsInTheBand) {
    const FeatureMatrix a = trajectory(300, 24, [](double t) { return t; });
    const FeatureMatrix b = trajectory(320, 24, [](double t) { return t * 300.0 / 320.0 + 4 * std::sin(t / 40); });
    const DtwResult full = dtwInWindow(a, b, fullWindow(a.rows, b.rows), 1.0);
    DtwOptions options;
    options.bandRadius = 30;
    const Result<DtwResult> banded = alignSequences(a, b, options);
    ASSERT_TRUE(banded.ok()) << banded.error().message;
    EXPECT_EQ(banded->method, SearchMethod::Band);
    EXPECT_LT(banded->cells, full.cells / 4);
    EXPECT_NEAR(banded->cost, full.cost, 1e-3 * full.cost + 1e-4);
}

TEST(Dtw, MultiscaleSearchFindsTheFullSearchPathInLinearMemory) {
    const auto warp = [](double t) { return 0.8 * t + 60 * std::sin(t / 300); };
    const FeatureMatrix a = trajectory(3000, 16, [](double t) { return t; });
    const FeatureMatrix b = trajectory(3500, 16, warp);
    const DtwResult full = dtwInWindow(a, b, fullWindow(a.rows, b.rows), 1.0);

    DtwOptions options;
    options.maxCells = 200'000; // forces three levels of coarsening for this pair
    const Result<DtwResult> fast = alignSequences(a, b, options);
    ASSERT_TRUE(fast.ok()) << fast.error().message;
    EXPECT_EQ(fast->method, SearchMethod::Multiscale);
    EXPECT_LT(fast->cells, full.cells / 10);
    EXPECT_LT(fast->peakBytes, full.peakBytes / 5);
    EXPECT_NEAR(fast->cost, full.cost, 0.01 * full.cost + 1e-3);
    pathCost(fast->path, a, b, 1.0);
}

TEST(Dtw, AReusedWorkspaceGivesTheResultsOfAFreshOne) {
    DtwWorkspace workspace;
    const FeatureMatrix big = randomFeatures(140, 9, 5);
    const FeatureMatrix bigB = randomFeatures(150, 9, 6);
    const FeatureMatrix small = randomFeatures(20, 9, 7);
    const FeatureMatrix smallB = randomFeatures(31, 9, 8);
    for (int round = 0; round < 2; ++round) {
        for (const auto& [a, b] : {std::pair{&big, &bigB}, {&small, &smallB}, {&bigB, &small}}) {
            const DtwResult reused = dtwInWindow(*a, *b, fullWindow(a->rows, b->rows), 1.0, &workspace);
            const DtwResult fresh = dtwInWindow(*a, *b, fullWindow(a->rows, b->rows), 1.0);
            EXPECT_EQ(reused.cost, fresh.cost);
            ASSERT_EQ(reused.path.size(), fresh.path.size());
            for (std::size_t k = 0; k < fresh.path.size(); ++k) {
                ASSERT_EQ(reused.path[k].row, fresh.path[k].row);
                ASSERT_EQ(reused.path[k].column, fresh.path[k].column);
            }
        }
        const SearchWindow band = sakoeChibaBand(big.rows, bigB.rows, 7);
        EXPECT_EQ(dtwInWindow(big, bigB, band, 2.0, &workspace).cost, dtwInWindow(big, bigB, band, 2.0).cost);
    }
}

TEST(Dtw, RejectsEmptyOrMismatchedInput) {
    const FeatureMatrix a = randomFeatures(10, 4, 1);
    const FeatureMatrix b = randomFeatures(10, 5, 2);
    const FeatureMatrix empty{0, 4, {}};
    Result<DtwResult> r = alignSequences(a, empty, {});
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("empty"), std::string::npos) << r.error().message;
    r = alignSequences(a, b, {});
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("feature sizes differ"), std::string::npos) << r.error().message;
    DtwOptions bad;
    bad.diagonalWeight = 0;
    EXPECT_FALSE(alignSequences(a, a, bad).ok());
}

TEST(Features, NormalizeAndCoarsen) {
    FeatureMatrix m{3, 2, {3, 4, 0, 0, 1, 0}};
    normalizeRows(m);
    EXPECT_FLOAT_EQ(m.row(0)[0], 0.6f);
    EXPECT_FLOAT_EQ(m.row(0)[1], 0.8f);
    EXPECT_FLOAT_EQ(m.row(1)[0], 0.0f); // a zero row stays zero
    const FeatureMatrix c = coarsen(m);
    ASSERT_EQ(c.rows, 2u);
    EXPECT_FLOAT_EQ(c.row(0)[0], 0.6f); // (0.6, 0.8) + (0, 0), renormalized
    EXPECT_FLOAT_EQ(c.row(1)[0], 1.0f); // the odd last row alone
}

} // namespace
} // namespace vkface::align
