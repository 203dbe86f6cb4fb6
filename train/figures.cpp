#include "train/figures.hpp"

#include "core/image_file.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <numeric>

namespace vkface::train {

namespace {

using synth::Camera;

constexpr int kTileScale = 2;
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kPaper(255, 255, 255);

// The camera's field of a stored frame, in OpenCV's BGR order, at kTileScale.
Result<cv::Mat> fieldTile(const synth::Dataset& d, Camera camera, std::uint64_t frame) {
    VKFACE_ASSIGN(const renderer::Image image, d.image(camera, frame));
    const synth::StoredLayout l = d.layout(camera);
    const cv::Mat whole(static_cast<int>(image.height), static_cast<int>(image.width),
                        image.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
    cv::Mat field = whole(cv::Rect(static_cast<int>(l.fieldX), static_cast<int>(l.fieldY),
                                   static_cast<int>(l.fieldWidth), static_cast<int>(l.fieldHeight)));
    cv::Mat bgr;
    cv::cvtColor(field, bgr, image.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_GRAY2BGR);
    cv::Mat tile;
    cv::resize(bgr, tile, {}, kTileScale, kTileScale, cv::INTER_NEAREST);
    return tile;
}

void text(cv::Mat& image, const std::string& s, int x, int y, double scale = 0.4, cv::Scalar colour = kInk) {
    cv::putText(image, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

// The predictions of the camera that predicts `shape` and that shape's column there.
struct ShapeColumn {
    Camera camera;
    const CameraPredictions* predictions;
    const std::vector<float>* values;
    std::uint32_t column;
};

Result<ShapeColumn> columnOf(const Evaluation& e, const std::string& shape) {
    const std::optional<std::size_t> index = rig::indexOf(shape);
    if (!index) {
        return makeError(fmt::format("--shape {}: the rig has no such shape (`vkface rig` lists them)", shape));
    }
    const bool eye = *index >= rig::kLowerFaceCount;
    const CameraPredictions& p = eye ? e.eyeFrames : e.mouthFrames;
    if (p.outputs == 0) {
        return makeError(fmt::format("--shape {}: the model has no {} network, which predicts that shape", shape,
                                     eye ? "eye" : "mouth expression"));
    }
    const std::vector<float>* values = p.gated.empty() ? &p.expression : &p.gated;
    return ShapeColumn{eye ? Camera::Eye : Camera::Mouth, &p, values,
                       static_cast<std::uint32_t>(*index - p.firstShape)};
}

cv::Scalar activityColour(const std::string& activity) {
    if (activity == "neutral") {
        return {150, 150, 150};
    }
    if (activity == "sentence") {
        return {200, 110, 30}; // blue
    }
    if (activity == "expression") {
        return {40, 40, 210}; // red
    }
    if (activity == "eye-expression") {
        return {40, 160, 40}; // green
    }
    return {30, 140, 230}; // orange: expressive, by label only
}

} // namespace

Result<StripFigure> writeSortedStrip(const std::filesystem::path& png, const synth::Dataset& d, const Evaluation& e,
                                     const std::string& shape, std::uint32_t count) {
    VKFACE_ASSIGN(const ShapeColumn c, columnOf(e, shape));
    const CameraPredictions& p = *c.predictions;
    const std::size_t n = p.frames.size();
    count = static_cast<std::uint32_t>(std::min<std::size_t>(std::max<std::uint32_t>(count, 1), n));
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto value = [&](std::size_t row) { return (*c.values)[row * p.outputs + c.column]; };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return value(a) < value(b); });
    StripFigure figure;
    figure.shape = shape;
    std::vector<cv::Mat> tiles;
    for (std::uint32_t j = 0; j < count; ++j) {
        const std::size_t row = order[count == 1 ? 0 : j * (n - 1) / (count - 1)];
        const std::uint64_t frame = p.frames[row];
        figure.frames.push_back(frame);
        figure.predicted.push_back(value(row));
        figure.truth.push_back(d.labels(c.camera).rigWeights(frame)[p.firstShape + c.column]);
        VKFACE_ASSIGN(cv::Mat tile, fieldTile(d, c.camera, frame));
        tiles.push_back(std::move(tile));
    }
    const int tw = tiles[0].cols, th = tiles[0].rows, gap = 4, header = 24, footer = 36;
    cv::Mat canvas(header + th + footer, static_cast<int>(count) * (tw + gap) + gap, CV_8UC3, kPaper);
    text(canvas,
         fmt::format("{} {} frames sorted by predicted {}{}", n, evalSplitName(e.split), shape,
                     p.gated.empty() || c.camera == Camera::Eye ? "" : " (gated)"),
         gap, 16, 0.45);
    for (std::uint32_t j = 0; j < count; ++j) {
        const int x = gap + static_cast<int>(j) * (tw + gap);
        tiles[j].copyTo(canvas(cv::Rect(x, header, tw, th)));
        text(canvas, fmt::format("pred {:.2f}", figure.predicted[j]), x + 2, header + th + 14);
        text(canvas, fmt::format("true {:.2f}", figure.truth[j]), x + 2, header + th + 30, 0.4, {90, 90, 90});
    }
    VKFACE_TRY(writeImageFile(png, canvas));
    return figure;
}

std::string frameActivity(const synth::Dataset& d, Camera camera, std::uint64_t frame) {
    const synth::Sequence& s = d.sequenceOf(camera, frame);
    // The labels' times and the sequence's start went through text: allow for their rounding.
    const double t = d.labels(camera).times[frame] - s.start + 1e-6;
    const auto segments = s.about.find("segments");
    if (segments != s.about.end() && segments->is_array()) {
        for (const nlohmann::json& seg : *segments) {
            if (t >= seg.value("start", 0.0) && t < seg.value("end", 0.0)) {
                return seg.value("kind", std::string("expressive"));
            }
        }
    }
    return d.labels(camera).neutral[frame] >= 0.5f ? "neutral" : "expressive";
}

Result<EmbeddingFigure> writeEmbedding(const std::filesystem::path& png, const synth::Dataset& d, const Evaluation& e,
                                       const EmbeddingOptions& options) {
    const bool mouth = e.mouthFrames.outputs != 0;
    const CameraPredictions& p = mouth ? e.mouthFrames : e.eyeFrames;
    if (p.outputs == 0) {
        return makeError("the embedding needs a mouth or eye expression network in the model");
    }
    const std::vector<float>& values = p.gated.empty() ? p.expression : p.gated;
    const std::size_t n = std::min<std::size_t>(p.frames.size(), std::max<std::uint32_t>(options.maxPoints, 2));
    std::vector<float> points;
    std::vector<std::uint64_t> frames;
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t row = j * p.frames.size() / n;
        frames.push_back(p.frames[row]);
        points.insert(points.end(), values.begin() + row * p.outputs, values.begin() + (row + 1) * p.outputs);
    }
    EmbeddingFigure figure;
    figure.method = options.tsne ? "t-SNE" : "PCA";
    figure.points = n;
    const std::vector<float> xy = options.tsne ? tsne(points, p.outputs, options.tsneOptions) : pca(points, p.outputs);
    float lo[2] = {0, 0}, hi[2] = {0, 0};
    for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 2; ++a) {
            lo[a] = i ? std::min(lo[a], xy[2 * i + a]) : xy[2 * i + a];
            hi[a] = i ? std::max(hi[a], xy[2 * i + a]) : xy[2 * i + a];
        }
    }
    const int size = 640, margin = 40, top = 70;
    cv::Mat canvas(size + top, size, CV_8UC3, kPaper);
    text(canvas,
         fmt::format("{} of the predicted {} weights ({}{}), {} {} frames", figure.method, mouth ? "mouth" : "eye",
                     p.outputs, !p.gated.empty() ? ", gated" : "", n, evalSplitName(e.split)),
         10, 20, 0.5);
    const Camera camera = mouth ? Camera::Mouth : Camera::Eye;
    std::vector<std::string> activity(n);
    for (std::size_t i = 0; i < n; ++i) {
        activity[i] = frameActivity(d, camera, frames[i]);
        ++figure.activities[activity[i]];
    }
    int legendX = 10;
    for (const auto& [name, shown] : figure.activities) {
        cv::circle(canvas, {legendX + 5, 42}, 5, activityColour(name), cv::FILLED, cv::LINE_AA);
        const std::string label = fmt::format("{} ({})", name, shown);
        text(canvas, label, legendX + 14, 46);
        legendX += 24 + static_cast<int>(label.size()) * 7;
    }
    for (std::size_t i = 0; i < n; ++i) {
        auto at = [&](int a) {
            const float span = hi[a] - lo[a];
            return margin + static_cast<int>((span > 0 ? (xy[2 * i + a] - lo[a]) / span : 0.5f) * (size - 2 * margin));
        };
        cv::circle(canvas, {at(0), top + at(1)}, 3, activityColour(activity[i]), cv::FILLED, cv::LINE_AA);
    }
    VKFACE_TRY(writeImageFile(png, canvas));
    return figure;
}

} // namespace vkface::train
