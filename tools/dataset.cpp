// vkface dataset: what a training dataset holds (info), a contact sheet of its frames with their labels
// (sheet), one frame's network input under random training augmentations (augment-sheet), and a dataset made from a
// recorded session and its aligned labels (from-session), so real recordings take the same path as synthetic ones:
// session -> vkface align -> dataset.
#include "tools/commands.hpp"

#include "core/files.hpp"
#include "engine/ops/augment.hpp"
#include "face/networks.hpp"
#include "rig/rig.hpp"
#include "synth/dataset.hpp"
#include "synth/session.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>

namespace vkface::tools {

namespace {

namespace fs = std::filesystem;
using synth::Camera;

struct InfoOptions {
    std::string folder;
    bool verify = false;
};

Result<void> info(const InfoOptions& o) {
    VKFACE_ASSIGN(const synth::Dataset d, synth::Dataset::open(o.folder));
    if (o.verify) {
        VKFACE_TRY(d.verify());
    }
    fmt::print("dataset {}{}\n", o.folder, o.verify ? " (every frame decoded)" : "");
    fmt::print("  made by {}: {}\n", d.description().value("generator", "?"), d.description().at("made").dump());
    std::map<std::string, std::size_t> identities;
    for (const nlohmann::json& i : d.description().at("identities")) {
        ++identities[i.at("heldOut").get<bool>() ? "held-out" : "training"];
    }
    for (const auto& [split, count] : identities) {
        fmt::print("  {} identities: {}\n", split, count);
    }
    fmt::print("  sequences: {}\n", d.sequences().size());
    for (Camera camera : {Camera::Mouth, Camera::Eye}) {
        if (!d.has(camera)) {
            continue;
        }
        const synth::StoredLayout l = d.layout(camera);
        const rig::LabelTable& labels = d.labels(camera);
        const std::size_t rows = labels.rows();
        const double neutral = std::accumulate(labels.neutral.begin(), labels.neutral.end(), 0.0) /
                               static_cast<double>(std::max<std::size_t>(rows, 1));
        fmt::print("\n{} camera: {} frames at {} fps, {}x{} {} (the camera's field at {},{} {}x{}), neutral share "
                   "{:.1f}%\n",
                   synth::cameraName(camera), rows, synth::cameraFps(camera), l.width, l.height,
                   synth::storedChannels(camera) == 3 ? "RGB" : "gray", l.fieldX, l.fieldY, l.fieldWidth, l.fieldHeight,
                   100 * neutral);
        fmt::print("  {:<22} {:>9} {:>9} {:>7} {:>7}\n", "shape", "> 0.1 %", "> 0.5 %", "mean", "max");
        for (std::size_t c = 0; c < labels.shapes.size(); ++c) {
            std::size_t over01 = 0, over05 = 0;
            double sum = 0, max = 0;
            for (std::size_t r = 0; r < rows; ++r) {
                const double w = labels.weight(r, c);
                over01 += w > 0.1;
                over05 += w > 0.5;
                sum += w;
                max = std::max(max, w);
            }
            const double n = static_cast<double>(std::max<std::size_t>(rows, 1));
            fmt::print("  {:<22} {:>9.2f} {:>9.2f} {:>7.3f} {:>7.3f}\n", rig::shapes()[labels.shapes[c]].name,
                       100.0 * double(over01) / n, 100.0 * double(over05) / n, sum / n, max);
        }
    }
    return {};
}

// Encodes a sheet as the smallest PNG zlib makes (sheets get committed and mailed) and writes it atomically.
Result<void> writeSheet(const cv::Mat& canvas, const std::string& output) {
    std::vector<std::uint8_t> png;
    if (fs::path(output).extension() != ".png" ||
        !cv::imencode(".png", canvas, png, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
        return makeError(fmt::format("cannot write the sheet '{}': give a .png file", output));
    }
    return replaceFile(output, std::as_bytes(std::span(png)));
}

struct SheetOptions {
    std::string folder;
    std::string output;
    std::string camera = "mouth";
    int tiles = 24;
    int columns = 6;
    int scale = 2;
};

// A tile per frame, frames spread evenly over the sequences (so over identities and lighting), each with
// its sequence's identity and its three largest weights written under it.
Result<void> sheet(const SheetOptions& o) {
    if (o.camera != "mouth" && o.camera != "eye") {
        return makeError(fmt::format("--camera must be mouth or eye, not '{}'", o.camera));
    }
    if (o.tiles < 1 || o.columns < 1 || o.scale < 1 || o.scale > 8) {
        return makeError("--tiles and --columns must be positive and --scale in 1..8");
    }
    const Camera camera = o.camera == "mouth" ? Camera::Mouth : Camera::Eye;
    VKFACE_ASSIGN(const synth::Dataset d, synth::Dataset::open(o.folder));
    if (!d.has(camera) || d.frames(camera) == 0) {
        return makeError(fmt::format("{} has no {} frames", o.folder, o.camera));
    }
    const synth::StoredLayout l = d.layout(camera);
    const int tileW = static_cast<int>(l.width) * o.scale, tileH = static_cast<int>(l.height) * o.scale;
    const int textH = 44, pad = 4;
    const int tiles = static_cast<int>(std::min<std::uint64_t>(static_cast<std::uint64_t>(o.tiles), d.frames(camera)));
    const int columns = std::min(o.columns, tiles);
    const int rows = (tiles + columns - 1) / columns;
    cv::Mat canvas(rows * (tileH + textH + pad) + pad, columns * (tileW + pad) + pad, CV_8UC3, cv::Scalar(24, 24, 24));
    const rig::LabelTable& labels = d.labels(camera);
    for (int i = 0; i < tiles; ++i) {
        const std::uint64_t index =
            (d.frames(camera) - 1) * static_cast<std::uint64_t>(i) / static_cast<std::uint64_t>(std::max(tiles - 1, 1));
        VKFACE_ASSIGN(const renderer::Image image, d.image(camera, index));
        cv::Mat pixels(static_cast<int>(image.height), static_cast<int>(image.width),
                       image.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
        cv::Mat bgr, big;
        cv::cvtColor(pixels, bgr, image.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_GRAY2BGR);
        cv::resize(bgr, big, cv::Size(tileW, tileH), 0, 0, cv::INTER_NEAREST);
        const int x = pad + (i % columns) * (tileW + pad), y = pad + (i / columns) * (tileH + textH + pad);
        big.copyTo(canvas(cv::Rect(x, y, tileW, tileH)));
        // The camera's own field within the stored margin.
        cv::rectangle(canvas,
                      cv::Rect(x + static_cast<int>(l.fieldX) * o.scale, y + static_cast<int>(l.fieldY) * o.scale,
                               static_cast<int>(l.fieldWidth) * o.scale, static_cast<int>(l.fieldHeight) * o.scale),
                      cv::Scalar(80, 80, 80), 1);

        std::vector<std::size_t> order(labels.shapes.size());
        std::iota(order.begin(), order.end(), 0);
        std::partial_sort(
            order.begin(), order.begin() + std::min<std::ptrdiff_t>(3, std::ssize(order)), order.end(),
            [&](std::size_t a, std::size_t b) { return labels.weight(index, a) > labels.weight(index, b); });
        const synth::Sequence& s = d.sequenceOf(camera, index);
        std::vector<std::string> lines = {
            fmt::format("#{} id {} {}", index, s.identity, labels.neutral[index] >= 0.5f ? "neutral" : "")};
        for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k) {
            const float w = labels.weight(index, order[k]);
            if (w < 0.05f) {
                break;
            }
            lines.push_back(fmt::format("{} {:.2f}", rig::shapes()[labels.shapes[order[k]]].name, w));
        }
        for (std::size_t k = 0; k < lines.size() && k < 4; ++k) {
            cv::putText(canvas, lines[k], cv::Point(x + 2, y + tileH + 10 + 11 * static_cast<int>(k)),
                        cv::FONT_HERSHEY_PLAIN, 0.75, cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
        }
    }
    VKFACE_TRY(writeSheet(canvas, o.output));
    fmt::print("wrote {} ({} {} frames of {})\n", o.output, tiles, o.camera, o.folder);
    return {};
}

struct AugmentSheetOptions {
    std::string folder;
    std::string output;
    std::string camera = "mouth";
    std::int64_t frame = -1; // -1: the dataset's middle frame
    int count = 11;
    int columns = 4;
    int scale = 3;
    std::uint64_t seed = 1;
};

// One frame's large network input as training sees it (ops::Augment, the default ranges): unaugmented first
// (what inference sees), then under `count` random augmentations.
Result<void> augmentSheet(const AugmentSheetOptions& o, const GlobalOptions& global) {
    if (o.camera != "mouth" && o.camera != "eye") {
        return makeError(fmt::format("--camera must be mouth or eye, not '{}'", o.camera));
    }
    if (o.count < 1 || o.count > 127 || o.columns < 1 || o.scale < 1 || o.scale > 8) {
        return makeError("--count must be in 1..127, --columns positive and --scale in 1..8");
    }
    const Camera camera = o.camera == "mouth" ? Camera::Mouth : Camera::Eye;
    VKFACE_ASSIGN(const synth::Dataset d, synth::Dataset::open(o.folder));
    if (!d.has(camera) || d.frames(camera) == 0) {
        return makeError(fmt::format("{} has no {} frames", o.folder, o.camera));
    }
    const std::uint64_t index = o.frame < 0 ? d.frames(camera) / 2 : static_cast<std::uint64_t>(o.frame);
    if (index >= d.frames(camera)) {
        return makeError(
            fmt::format("--frame {} is past the dataset's {} {} frames", index, d.frames(camera), o.camera));
    }
    VKFACE_ASSIGN(const renderer::Image image, d.image(camera, index));
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    const synth::StoredLayout l = d.layout(camera);
    const face::NetworkConfig network;
    const ops::AugmentConfig config{.format = image.channels == 3 ? ops::PixelFormat::Rgb8 : ops::PixelFormat::Gray8,
                                    .frameWidth = l.width,
                                    .frameHeight = l.height,
                                    .field = {l.fieldX, l.fieldY, l.fieldWidth, l.fieldHeight},
                                    .outWidth = network.largeWidth,
                                    .outHeight = network.largeHeight,
                                    .maxItems = static_cast<std::uint32_t>(o.count + 1)};
    VKFACE_ASSIGN(ops::Augment op, ops::Augment::create(*device, config, "augment sheet"));
    std::mt19937_64 rng(o.seed);
    std::vector<ops::AugmentParams> params{ops::AugmentParams{}};
    const std::vector<ops::AugmentParams> drawn = ops::drawAugment(rng, static_cast<std::uint32_t>(o.count), 1);
    params.insert(params.end(), drawn.begin(), drawn.end());
    const std::vector<std::uint32_t> frames(params.size(), 0);
    VKFACE_TRY(op.setItems(frames, params));
    std::vector<std::uint8_t> bytes = image.pixels;
    bytes.resize((bytes.size() + 15) / 16 * 16, 0);
    VKFACE_ASSIGN(const Buffer frameBuffer,
                  Buffer::create(*device, bytes.size(), kStorageUsage, MemoryUse::Device, "augment sheet frame"));
    VKFACE_TRY(uploadBytes(*device, frameBuffer, 0, std::as_bytes(std::span(bytes))));
    const auto items = static_cast<std::uint32_t>(params.size());
    VKFACE_ASSIGN(const Tensor out, Tensor::create(*device, {op.outputShape(items)}, "augment sheet"));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(*device, "augment sheet"));
    Result<void> recorded;
    VKFACE_TRY(device->submitAndWait(
        [&](VkCommandBuffer cmd) {
            Recorder recorder(*device, cmd, arena);
            const TensorView view = out.view();
            op.record(recorder, frameBuffer.handle(), frameBuffer.size(), std::span(&view, 1));
            recorded = recorder.finish();
        },
        "the augment sheet"));
    VKFACE_TRY(recorded);
    VKFACE_ASSIGN(const std::vector<float> values, out.download());

    const int w = static_cast<int>(config.outWidth), h = static_cast<int>(config.outHeight);
    const int tileW = w * o.scale, tileH = h * o.scale, pad = 4, channels = static_cast<int>(op.channels());
    const int columns = std::min<int>(o.columns, static_cast<int>(items));
    const int rows = (static_cast<int>(items) + columns - 1) / columns;
    cv::Mat canvas(rows * (tileH + pad) + pad, columns * (tileW + pad) + pad, CV_8UC3, cv::Scalar(24, 24, 24));
    for (int i = 0; i < static_cast<int>(items); ++i) {
        cv::Mat tile(h, w, CV_8UC3);
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                for (int c = 0; c < 3; ++c) {
                    const std::size_t at = ((std::size_t(i) * channels + std::min(c, channels - 1)) * h + y) * w + x;
                    // NCHW RGB planes to OpenCV's BGR pixels.
                    tile.at<cv::Vec3b>(y, x)[2 - c] = cv::saturate_cast<std::uint8_t>(values[at] * 255.0f);
                }
            }
        }
        cv::Mat big;
        cv::resize(tile, big, cv::Size(tileW, tileH), 0, 0, cv::INTER_NEAREST);
        big.copyTo(
            canvas(cv::Rect(pad + (i % columns) * (tileW + pad), pad + (i / columns) * (tileH + pad), tileW, tileH)));
    }
    VKFACE_TRY(writeSheet(canvas, o.output));
    fmt::print("wrote {}: {} frame {}, unaugmented then {} augmentations (seed {})\n", o.output, o.camera, index,
               o.count, o.seed);
    return {};
}

struct FromSessionCommandOptions {
    std::string session;
    std::string labels;
    std::string output;
    std::uint32_t identity = 0;
    bool heldOut = false;
    bool force = false;
};

Result<void> fromSession(const FromSessionCommandOptions& o) {
    VKFACE_ASSIGN(const rig::LabelTable labels, rig::readLabels(o.labels));
    synth::FromSessionOptions options;
    options.identity = o.identity;
    options.split = o.heldOut ? synth::Split::HeldOut : synth::Split::Training;
    options.dataset.force = o.force;
    options.dataset.description = {{"from", "session"}, {"session", o.session}, {"labels", o.labels}};
    VKFACE_ASSIGN(const synth::FromSessionSummary summary,
                  synth::datasetFromSession(o.session, labels, o.output, options));
    fmt::print("wrote {}: {} mouth and {} eye frames ({} and {} outside the labels' time span left out)\n", o.output,
               summary.frames[0], summary.frames[1], summary.skipped[0], summary.skipped[1]);
    return {};
}

void setupDataset(CLI::App& cmd, GlobalOptions& global) {
    cmd.description("Inspect training datasets, draw contact sheets, and make datasets of recorded sessions");
    cmd.require_subcommand(1);

    auto io = std::make_shared<InfoOptions>();
    CLI::App* infoCmd =
        cmd.add_subcommand("info", "Frames, identities, split, label coverage per shape, neutral share");
    infoCmd->add_option("folder", io->folder, "A dataset folder")->required();
    infoCmd->add_flag("--verify", io->verify, "Decode every frame (finds damage inside files)");
    infoCmd->callback([io] {
        if (Result<void> r = info(*io); !r) {
            fail(r.error().message);
        }
    });

    auto so = std::make_shared<SheetOptions>();
    CLI::App* sheetCmd = cmd.add_subcommand("sheet", "A contact sheet of frames with their largest weights");
    sheetCmd->add_option("folder", so->folder, "A dataset folder")->required();
    sheetCmd->add_option("--output,-o", so->output, "The image to write (.png)")->required();
    sheetCmd->add_option("--camera", so->camera, "mouth or eye")->capture_default_str();
    sheetCmd->add_option("--tiles", so->tiles, "Frames to show, spread over the dataset")->capture_default_str();
    sheetCmd->add_option("--columns", so->columns, "Tiles per row")->capture_default_str();
    sheetCmd->add_option("--scale", so->scale, "Pixels per stored pixel")->capture_default_str();
    sheetCmd->callback([so] {
        if (Result<void> r = sheet(*so); !r) {
            fail(r.error().message);
        }
    });

    auto ao = std::make_shared<AugmentSheetOptions>();
    CLI::App* augmentCmd =
        cmd.add_subcommand("augment-sheet", "One frame's network input under random training augmentations");
    augmentCmd->add_option("folder", ao->folder, "A dataset folder")->required();
    augmentCmd->add_option("--output,-o", ao->output, "The image to write (.png)")->required();
    augmentCmd->add_option("--camera", ao->camera, "mouth or eye")->capture_default_str();
    augmentCmd->add_option("--frame", ao->frame, "The frame's index (-1: the middle one)")->capture_default_str();
    augmentCmd->add_option("--count", ao->count, "Augmentations to show")->capture_default_str();
    augmentCmd->add_option("--columns", ao->columns, "Tiles per row")->capture_default_str();
    augmentCmd->add_option("--scale", ao->scale, "Pixels per network input pixel")->capture_default_str();
    augmentCmd->add_option("--seed", ao->seed, "Seed of the augmentations' draws")->capture_default_str();
    augmentCmd->callback([ao, &global] {
        if (Result<void> r = augmentSheet(*ao, global); !r) {
            fail(r.error().message);
        }
    });

    auto fo = std::make_shared<FromSessionCommandOptions>();
    CLI::App* fromCmd = cmd.add_subcommand(
        "from-session", "A dataset of a recorded session and its labels (e.g. carried by `vkface align`)");
    fromCmd->add_option("session", fo->session, "A session folder (vkface record, vkface synth --session)")->required();
    fromCmd->add_option("--labels", fo->labels, "The session's labels, frame,time,<shapes>,neutral")->required();
    fromCmd->add_option("--output,-o", fo->output, "The dataset folder to write")->required();
    fromCmd->add_option("--identity", fo->identity, "A number naming the recorded subject")->capture_default_str();
    fromCmd->add_flag("--held-out", fo->heldOut, "The subject is held out from training");
    fromCmd->add_flag("--force", fo->force, "Replace the output folder if it exists");
    fromCmd->callback([fo] {
        if (Result<void> r = fromSession(*fo); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(dataset, setupDataset);

} // namespace vkface::tools
