#include "align/plot.hpp"

#include "core/image_file.hpp"
#include "rig/rig.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <fmt/format.h>
#include <numeric>

namespace vkface::align {

namespace {

constexpr int kWidth = 960;
constexpr int kMatrixSize = 420;
constexpr int kCurveHeight = 120;
constexpr int kMargin = 60;
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kReferenceColour(200, 120, 40);  // blue-ish (BGR)
const cv::Scalar kTransferredColour(40, 80, 220); // red-ish
const cv::Scalar kPathColour(255, 255, 255);

void text(cv::Mat& image, const std::string& s, cv::Point at, double scale = 0.45) {
    cv::putText(image, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kInk, 1, cv::LINE_AA);
}

void drawMatrix(cv::Mat& image, const Alignment& a, cv::Rect area) {
    const CostPreview& p = a.preview;
    cv::Mat cost(static_cast<int>(p.rows), static_cast<int>(p.columns), CV_32F, const_cast<float*>(p.cost.data()));
    double lo = 0, hi = 1;
    cv::minMaxLoc(cost, &lo, &hi);
    cv::Mat grey;
    cost.convertTo(grey, CV_8U, 255.0 / std::max(hi - lo, 1e-6), -lo * 255.0 / std::max(hi - lo, 1e-6));
    cv::Mat flipped, coloured, scaled;
    cv::flip(grey, flipped, 0); // reference time runs upward
    cv::applyColorMap(255 - flipped, coloured, cv::COLORMAP_VIRIDIS);
    cv::resize(coloured, scaled, area.size(), 0, 0, cv::INTER_NEAREST);
    scaled.copyTo(image(area));

    const double rows = static_cast<double>(a.referenceSpeech.frames);
    const double columns = static_cast<double>(a.subjectSpeech.frames);
    std::vector<cv::Point> line;
    const std::size_t stride = std::max<std::size_t>(1, a.dtw.path.size() / 2000);
    for (std::size_t k = 0; k < a.dtw.path.size(); k += stride) {
        const PathPoint& q = a.dtw.path[k];
        line.emplace_back(area.x + static_cast<int>((q.column + 0.5) / columns * area.width),
                          area.y + area.height - static_cast<int>((q.row + 0.5) / rows * area.height));
    }
    cv::polylines(image, line, false, kPathColour, 2, cv::LINE_AA);
    cv::rectangle(image, area, kInk, 1);
    text(image, fmt::format("{:.2f} s", a.subjectSpeech.begin), {area.x, area.y + area.height + 18});
    text(image, fmt::format("{:.2f} s", a.subjectSpeech.end), {area.x + area.width - 50, area.y + area.height + 18});
    text(image, "subject speech", {area.x + area.width / 2 - 50, area.y + area.height + 36});
    text(image, fmt::format("{:.2f} s", a.referenceSpeech.begin), {area.x - 56, area.y + area.height});
    text(image, fmt::format("{:.2f} s", a.referenceSpeech.end), {area.x - 56, area.y + 12});
    text(image, "reference", {area.x - 62, area.y + area.height / 2 - 8});
    text(image, "speech", {area.x - 62, area.y + area.height / 2 + 10});
    text(image, "local cost: bright = similar frames", {area.x + area.width + 16, area.y + 12});
    text(image, "white: the DTW path", {area.x + area.width + 16, area.y + 32});
}

std::vector<std::size_t> busiestColumns(const LabelTable& labels, std::size_t count) {
    const std::size_t columns = labels.shapes.size();
    std::vector<double> variance(columns, 0);
    for (std::size_t c = 0; c < columns; ++c) {
        double sum = 0, sq = 0;
        for (std::size_t r = 0; r < labels.rows(); ++r) {
            sum += labels.weight(r, c);
            sq += static_cast<double>(labels.weight(r, c)) * labels.weight(r, c);
        }
        const double n = static_cast<double>(labels.rows());
        variance[c] = sq / n - (sum / n) * (sum / n);
    }
    std::vector<std::size_t> order(columns);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t x, std::size_t y) { return variance[x] > variance[y]; });
    order.resize(std::min(count, columns));
    return order;
}

void drawCurve(cv::Mat& image, const LabelTable& labels, std::size_t column, double seconds, cv::Rect area,
               const cv::Scalar& colour) {
    std::vector<cv::Point> line;
    for (std::size_t r = 0; r < labels.rows(); ++r) {
        line.emplace_back(area.x + static_cast<int>(labels.times[r] / seconds * area.width),
                          area.y + area.height - static_cast<int>(labels.weight(r, column) * area.height));
    }
    cv::polylines(image, line, false, colour, 2, cv::LINE_AA);
}

} // namespace

Result<void> writeAlignmentPlot(const std::filesystem::path& png, const Alignment& alignment,
                                const LabelTable* reference, const LabelTable* transferred,
                                const PlotOptions& options) {
    if (alignment.preview.cost.empty()) {
        return makeError("this alignment kept no cost matrix to plot (align with a preview size, e.g. --plot)");
    }
    const bool curves = reference != nullptr && transferred != nullptr && reference->shapes == transferred->shapes;
    const std::vector<std::size_t> shown =
        curves ? busiestColumns(*reference, options.curves) : std::vector<std::size_t>{};
    const int height = kMargin + kMatrixSize + 50 + static_cast<int>(shown.size()) * (kCurveHeight + 24) + 20;
    cv::Mat image(height, kWidth, CV_8UC3, cv::Scalar(250, 250, 250));
    text(image, options.title, {kMargin, 24}, 0.6);
    text(image,
         fmt::format("{} search, {} x {} frames, mean path cost {:.3f}", searchMethodName(alignment.dtw.method),
                     alignment.referenceSpeech.frames, alignment.subjectSpeech.frames, alignment.dtw.normalizedCost),
         {kMargin, 46});
    drawMatrix(image, alignment, cv::Rect(kMargin + 10, kMargin, kMatrixSize, kMatrixSize));

    const double seconds = std::max(alignment.referenceDuration, alignment.subjectDuration);
    int y = kMargin + kMatrixSize + 50;
    for (std::size_t column : shown) {
        const cv::Rect area(kMargin + 10, y, kWidth - 2 * kMargin - 10, kCurveHeight);
        cv::rectangle(image, area, cv::Scalar(200, 200, 200), 1);
        drawCurve(image, *reference, column, seconds, area, kReferenceColour);
        drawCurve(image, *transferred, column, seconds, area, kTransferredColour);
        text(image, std::string(rig::shapes()[reference->shapes[column]].name), {area.x + 6, area.y + 16});
        y += kCurveHeight + 24;
    }
    if (!shown.empty()) {
        text(image, fmt::format("0 s .. {:.2f} s   blue: reference   red: transferred to the subject", seconds),
             {kMargin + 10, y - 6});
    }
    return writeImageFile(png, image);
}

} // namespace vkface::align
