#include "align/dtw.hpp"

#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

namespace vkface::align {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Rows per GEMM block: enough for an efficient GEMM on a wide window, no more than about the window's
// width on a narrow one (a block spans the union of its rows' columns).
std::size_t blockRows(const SearchWindow& w) {
    return std::clamp<std::size_t>(w.cells() / w.rows, 16, 128);
}

enum Step : std::uint8_t { kDiagonal = 0, kUp = 1, kLeft = 2, kStart = 3 };

} // namespace

void normalizeRows(FeatureMatrix& m) {
    for (std::size_t i = 0; i < m.rows; ++i) {
        float* r = m.row(i);
        double sum = 0;
        for (std::size_t k = 0; k < m.dims; ++k) {
            sum += static_cast<double>(r[k]) * r[k];
        }
        if (sum > 0) {
            const auto scale = static_cast<float>(1.0 / std::sqrt(sum));
            for (std::size_t k = 0; k < m.dims; ++k) {
                r[k] *= scale;
            }
        }
    }
}

FeatureMatrix coarsen(const FeatureMatrix& m) {
    FeatureMatrix c;
    c.rows = (m.rows + 1) / 2;
    c.dims = m.dims;
    c.data.resize(c.rows * c.dims);
    for (std::size_t i = 0; i < c.rows; ++i) {
        const float* x = m.row(2 * i);
        const float* y = 2 * i + 1 < m.rows ? m.row(2 * i + 1) : nullptr;
        float* out = c.row(i);
        for (std::size_t k = 0; k < m.dims; ++k) {
            out[k] = x[k] + (y ? y[k] : 0.0f);
        }
    }
    normalizeRows(c);
    return c;
}

std::size_t SearchWindow::cells() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < rows; ++i) {
        n += end[i] - begin[i];
    }
    return n;
}

bool SearchWindow::valid() const {
    if (rows == 0 || columns == 0 || begin.size() != rows || end.size() != rows || begin[0] != 0 ||
        end[rows - 1] != columns) {
        return false;
    }
    for (std::size_t i = 0; i < rows; ++i) {
        if (begin[i] >= end[i] || end[i] > columns) {
            return false;
        }
        if (i > 0 && (begin[i] < begin[i - 1] || end[i] < end[i - 1] || begin[i] > end[i - 1])) {
            return false;
        }
    }
    return true;
}

SearchWindow fullWindow(std::size_t rows, std::size_t columns) {
    return SearchWindow{rows, columns, std::vector<std::size_t>(rows, 0), std::vector<std::size_t>(rows, columns)};
}

SearchWindow sakoeChibaBand(std::size_t rows, std::size_t columns, std::size_t radius) {
    SearchWindow w{rows, columns, std::vector<std::size_t>(rows), std::vector<std::size_t>(rows)};
    const double slope = rows > 1 ? static_cast<double>(columns - 1) / static_cast<double>(rows - 1) : 0.0;
    // Consecutive rows must share a column, so the band is never narrower than the line's step per row.
    const auto r = static_cast<double>(std::max<std::size_t>(radius, static_cast<std::size_t>(std::ceil(slope))));
    for (std::size_t i = 0; i < rows; ++i) {
        const double centre = slope * static_cast<double>(i);
        w.begin[i] = static_cast<std::size_t>(std::max(0.0, std::ceil(centre - r)));
        w.end[i] = std::min(columns, static_cast<std::size_t>(std::floor(centre + r)) + 1);
    }
    w.begin[0] = 0;
    w.end[rows - 1] = columns;
    return w;
}

SearchWindow windowAroundCoarsePath(std::span<const PathPoint> coarse, std::size_t rows, std::size_t columns,
                                    std::size_t radius) {
    std::vector<std::size_t> lo(rows, columns), hi(rows, 0);
    for (const PathPoint& p : coarse) {
        for (std::size_t i = 2 * std::size_t{p.row}; i < std::min(rows, 2 * std::size_t{p.row} + 2); ++i) {
            lo[i] = std::min(lo[i], 2 * std::size_t{p.column});
            hi[i] = std::max(hi[i], std::min(columns, 2 * std::size_t{p.column} + 2));
        }
    }
    SearchWindow w{rows, columns, std::vector<std::size_t>(rows), std::vector<std::size_t>(rows)};
    // Widening by `radius` rows and columns: a sliding min/max of monotone sequences stays monotone.
    for (std::size_t i = 0; i < rows; ++i) {
        const std::size_t first = i > radius ? i - radius : 0;
        const std::size_t last = std::min(rows - 1, i + radius);
        const std::size_t l = lo[first];
        const std::size_t h = hi[last];
        w.begin[i] = l > radius ? l - radius : 0;
        w.end[i] = std::min(columns, h + radius);
    }
    return w;
}

const char* searchMethodName(SearchMethod m) {
    switch (m) {
    case SearchMethod::Full:
        return "full";
    case SearchMethod::Band:
        return "band";
    case SearchMethod::Multiscale:
        return "multiscale";
    }
    return "?";
}

DtwResult dtwInWindow(const FeatureMatrix& a, const FeatureMatrix& b, const SearchWindow& window, double diagonalWeight,
                      DtwWorkspace* workspace) {
    VKFACE_CHECK(a.dims == b.dims && window.rows == a.rows && window.columns == b.rows && window.valid());
    const std::size_t rows = a.rows;
    const std::size_t columns = b.rows;
    const auto w = static_cast<float>(diagonalWeight);

    DtwWorkspace local;
    DtwWorkspace& ws = workspace ? *workspace : local;
    std::vector<std::size_t>& offset = ws.offset;
    offset.assign(rows + 1, 0);
    for (std::size_t i = 0; i < rows; ++i) {
        offset[i + 1] = offset[i] + (window.end[i] - window.begin[i]);
    }
    std::vector<std::uint8_t>& steps = ws.steps;
    steps.resize(offset[rows]); // every cell is written before it is read
    // Accumulated costs of the previous and current row, shifted by one so that index 0 is a permanent
    // +inf before column 0; outside a row's window every entry is +inf.
    std::vector<float>& previous = ws.previous;
    std::vector<float>& current = ws.current;
    previous.assign(columns + 1, kInf);
    current.assign(columns + 1, kInf);
    std::vector<float>& block = ws.block;
    std::size_t blockBytes = 0;

    const std::size_t rowsPerBlock = blockRows(window);
    for (std::size_t i0 = 0; i0 < rows; i0 += rowsPerBlock) {
        const std::size_t i1 = std::min(rows, i0 + rowsPerBlock);
        const std::size_t c0 = window.begin[i0];
        const std::size_t span = window.end[i1 - 1] - c0;
        block.resize((i1 - i0) * span);
        blockBytes = std::max(blockBytes, block.size() * sizeof(float));
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(i1 - i0), static_cast<int>(span),
                    static_cast<int>(a.dims), 1.0f, a.row(i0), static_cast<int>(a.dims), b.row(c0),
                    static_cast<int>(b.dims), 0.0f, block.data(), static_cast<int>(span));

        for (std::size_t i = i0; i < i1; ++i) {
            const std::size_t begin = window.begin[i];
            const std::size_t end = window.end[i];
            const float* similarity = block.data() + (i - i0) * span;
            std::uint8_t* step = steps.data() + offset[i];
            if (i >= 2) {
                // `current` still holds row i−2; its cells left of this row's window must read as +inf.
                std::fill(current.begin() + static_cast<std::ptrdiff_t>(window.begin[i - 2] + 1),
                          current.begin() + static_cast<std::ptrdiff_t>(begin + 1), kInf);
            }
            float left = current[begin];
            for (std::size_t j = begin; j < end; ++j) {
                const float d = std::max(0.0f, 1.0f - similarity[j - c0]);
                const float up = previous[j + 1] + d;
                const float across = left + d;
                const float diagonal = previous[j] + w * d;
                float best = diagonal;
                std::uint8_t s = kDiagonal;
                if (up < best) {
                    best = up;
                    s = kUp;
                }
                if (across < best) {
                    best = across;
                    s = kLeft;
                }
                if (i == 0 && j == 0) {
                    best = d;
                    s = kStart;
                }
                current[j + 1] = best;
                step[j - begin] = s;
                left = best;
            }
            std::swap(previous, current);
        }
    }

    DtwResult result;
    result.cost = previous[columns];
    VKFACE_CHECK(std::isfinite(result.cost));
    result.cells = offset[rows];
    result.peakBytes =
        steps.size() + 2 * previous.size() * sizeof(float) + blockBytes + offset.size() * sizeof(std::size_t);

    std::size_t i = rows - 1;
    std::size_t j = columns - 1;
    result.path.reserve(rows + columns);
    while (true) {
        result.path.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
        const std::uint8_t s = steps[offset[i] + j - window.begin[i]];
        if (s == kStart) {
            break;
        }
        if (s != kLeft) {
            --i;
        }
        if (s != kUp) {
            --j;
        }
    }
    std::reverse(result.path.begin(), result.path.end());
    double weights = 1; // the start cell
    for (std::size_t k = 1; k < result.path.size(); ++k) {
        const bool diagonal =
            result.path[k].row != result.path[k - 1].row && result.path[k].column != result.path[k - 1].column;
        weights += diagonal ? diagonalWeight : 1.0;
    }
    result.normalizedCost = result.cost / weights;
    return result;
}

namespace {

DtwResult multiscale(const FeatureMatrix& a, const FeatureMatrix& b, const DtwOptions& options,
                     DtwWorkspace* workspace) {
    const std::size_t minRows = 2 * options.multiscaleRadius + 2;
    if (a.rows * b.rows <= options.maxCells || a.rows < minRows || b.rows < minRows) {
        return dtwInWindow(a, b, fullWindow(a.rows, b.rows), options.diagonalWeight, workspace);
    }
    const FeatureMatrix coarseA = coarsen(a);
    const FeatureMatrix coarseB = coarsen(b);
    const DtwResult coarse = multiscale(coarseA, coarseB, options, workspace);
    DtwResult fine = dtwInWindow(a, b, windowAroundCoarsePath(coarse.path, a.rows, b.rows, options.multiscaleRadius),
                                 options.diagonalWeight, workspace);
    fine.method = SearchMethod::Multiscale;
    // The coarser levels' features and searches were held while they ran; the finest may not be the peak.
    const std::size_t coarseBytes = (coarseA.data.size() + coarseB.data.size()) * sizeof(float) + coarse.peakBytes;
    fine.peakBytes = std::max(fine.peakBytes, coarseBytes);
    return fine;
}

} // namespace

Result<DtwResult> alignSequences(const FeatureMatrix& a, const FeatureMatrix& b, const DtwOptions& options,
                                 DtwWorkspace* workspace) {
    if (a.rows == 0 || b.rows == 0) {
        return makeError(fmt::format("cannot align an empty sequence ({} × {} frames)", a.rows, b.rows));
    }
    if (a.dims != b.dims || a.dims == 0) {
        return makeError(
            fmt::format("feature sizes differ ({} and {}): both sides need the same STFT options", a.dims, b.dims));
    }
    if (!(options.diagonalWeight > 0) || !std::isfinite(options.diagonalWeight)) {
        return makeError(fmt::format("diagonal step weight {} must be positive", options.diagonalWeight));
    }
    if (options.maxCells == 0 || options.multiscaleRadius == 0) {
        return makeError("the multiscale search needs a positive cell budget and radius");
    }
    if (a.rows > std::numeric_limits<std::uint32_t>::max() || b.rows > std::numeric_limits<std::uint32_t>::max()) {
        return makeError(fmt::format("{} × {} frames is beyond the aligner's 32-bit frame indices", a.rows, b.rows));
    }
    if (options.bandRadius > 0) {
        DtwResult banded =
            dtwInWindow(a, b, sakoeChibaBand(a.rows, b.rows, options.bandRadius), options.diagonalWeight, workspace);
        banded.method = SearchMethod::Band;
        return banded;
    }
    return multiscale(a, b, options, workspace);
}

} // namespace vkface::align
