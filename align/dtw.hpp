// Dynamic time warping over the cosine distance of two sequences of feature vectors.
//
// Rows of the cost matrix are the frames of sequence A (the reference), columns those of B (the subject);
// d(i, j) = 1 − a_i·b_j on unit-length vectors (cosine distance, in [0, 2]). The path runs from (0, 0) to
// (M−1, N−1) with the symmetric steps (1,0), (0,1), (1,1):
//   D(i, j) = min(D(i−1, j) + d, D(i, j−1) + d, D(i−1, j−1) + w·d)
// with diagonal weight w: 1 ("symmetric1", the default) slightly favours the diagonal, which keeps the
// path from lingering on one frame when two voices differ; 2 ("symmetric2") is neutral to slope.
//
// Only the cells of a SearchWindow are visited. Per visited cell the search keeps one byte (the step
// taken), so memory is cells + O(N) floats; the distances are computed a block of rows at a time with
// one single-threaded OpenBLAS GEMM per block and never stored whole. Pairs too big for the full matrix
// use a multiscale search (FastDTW-like: the path of the pair at half resolution, projected and widened
// by a radius, bounds the search at full resolution), which is linear in M + N. The multiscale path is
// not guaranteed optimal, only near it (the tests compare costs); set a band or raise maxCells to choose.
//
// Thread safety: free functions on caller-owned data; safe to call concurrently.
#pragma once

#include "core/result.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace vkface::align {

// Row-major rows × dims; rows are unit length (or zero) once normalized.
struct FeatureMatrix {
    std::size_t rows = 0;
    std::size_t dims = 0;
    std::vector<float> data;

    const float* row(std::size_t i) const { return data.data() + i * dims; }
    float* row(std::size_t i) { return data.data() + i * dims; }
};

// Scales every row to unit length; an all-zero row stays zero.
void normalizeRows(FeatureMatrix& m);
// Half the rows: each the normalized sum of two neighbours (a last odd row stands alone).
FeatureMatrix coarsen(const FeatureMatrix& m);

struct PathPoint {
    std::uint32_t row;    // frame of A (reference)
    std::uint32_t column; // frame of B (subject)
};

// Per row i, the columns [begin[i], end[i]) the search may visit. Valid windows have nondecreasing begin
// and end, begin[0] == 0, end[rows−1] == columns, and begin[i] ≤ end[i−1] (rows touch), so a path exists.
struct SearchWindow {
    std::size_t rows = 0;
    std::size_t columns = 0;
    std::vector<std::size_t> begin;
    std::vector<std::size_t> end;

    std::size_t cells() const;
    bool valid() const;
};

SearchWindow fullWindow(std::size_t rows, std::size_t columns);
// Sakoe-Chiba band around the straight line from (0, 0) to (rows−1, columns−1), `radius` columns either
// side (widened where the line is steeper than the radius allows a connected band).
SearchWindow sakoeChibaBand(std::size_t rows, std::size_t columns, std::size_t radius);
// The cells of a path found at half resolution, projected to full resolution and widened by `radius`.
SearchWindow windowAroundCoarsePath(std::span<const PathPoint> coarse, std::size_t rows, std::size_t columns,
                                    std::size_t radius);

enum class SearchMethod : std::uint8_t { Full, Band, Multiscale };
const char* searchMethodName(SearchMethod m);

struct DtwOptions {
    double diagonalWeight = 1.0;
    std::size_t bandRadius = 0;        // frames; 0: no Sakoe-Chiba band
    std::size_t maxCells = 4u << 20;   // larger pairs use the multiscale search (unless banded)
    std::size_t multiscaleRadius = 24; // frames at each level of the multiscale search
};

struct DtwResult {
    std::vector<PathPoint> path; // from (0, 0) to (M−1, N−1), each step one of the three
    double cost = 0;             // D(M−1, N−1)
    double normalizedCost = 0;   // cost / the path's summed step weights: the mean local distance on the path
    SearchMethod method = SearchMethod::Full;
    std::size_t cells = 0;     // cells visited at full resolution
    std::size_t peakBytes = 0; // the search's working memory at its peak: steps, rows, GEMM block, coarse levels
};

// Buffers a search may keep between calls, so that aligning many pairs does not allocate (and fault in)
// fresh memory for each. One per thread.
struct DtwWorkspace {
    std::vector<std::uint8_t> steps;
    std::vector<std::size_t> offset;
    std::vector<float> previous, current, block;
};

// DTW restricted to `window` (which must be valid for a.rows × b.rows); a and b must have equal dims.
DtwResult dtwInWindow(const FeatureMatrix& a, const FeatureMatrix& b, const SearchWindow& window, double diagonalWeight,
                      DtwWorkspace* workspace = nullptr);

// Picks the search: the band if one is set, the full matrix up to maxCells, else the multiscale search.
// Errors on empty sequences, mismatched dims or invalid options.
Result<DtwResult> alignSequences(const FeatureMatrix& a, const FeatureMatrix& b, const DtwOptions& options,
                                 DtwWorkspace* workspace = nullptr);

} // namespace vkface::align
