// vkface eval: trained face networks on a dataset's held-out frames (or another split): errors per shape and
// per rig group, neutral accuracy, the gate's effect on neutral and expressive frames, as a table and as JSON,
// and the paper's Figures 17 (frames sorted by one predicted weight) and 18 (an embedding of the predictions).
#include "tools/commands.hpp"

#include "core/files.hpp"
#include "tools/lib/progress.hpp"
#include "train/evaluation.hpp"
#include "train/figures.hpp"

#include <fmt/format.h>

#include <algorithm>

#include <memory>
#include <optional>

namespace vkface::tools {

namespace {

namespace fs = std::filesystem;

struct EvalOptions {
    std::string model;
    std::string dataset;
    std::string split = "held-out";
    std::string json;
    std::string figures;
    std::string shape = "jawOpen";
    std::string embedding = "tsne";
    std::uint32_t strip = 10;
    std::uint32_t batch = 16;
    std::uint64_t maxFrames = 0;
    float alpha = 1, beta = 0;
    std::string precision = "fp32";
    std::string networks; // comma-separated kinds to keep; empty: all the model has
};

// The kinds named in `list` ("mouth,neutral"); empty for an empty list (every network the model has).
Result<std::vector<face::NetworkKind>> parseNetworks(const std::string& list) {
    std::vector<face::NetworkKind> kinds;
    for (std::size_t begin = 0; !list.empty() && begin <= list.size();) {
        const std::size_t end = std::min(list.find(',', begin), list.size());
        VKFACE_ASSIGN(const face::NetworkKind kind, face::kindByName(list.substr(begin, end - begin)));
        kinds.push_back(kind);
        begin = end + 1;
    }
    return kinds;
}

// Keeps the networks of `wanted` (parsed from `list`), e.g. to evaluate the gate on a dataset without the eye
// camera; each must be in the model.
Result<void> keepNetworks(train::ModelSet& models, const std::vector<face::NetworkKind>& wanted,
                          const std::string& list) {
    for (const face::NetworkKind kind : wanted) {
        if (!models.find(kind)) {
            return makeError(fmt::format("--networks {}: the model {} has no {} network", list, models.source,
                                         face::kindName(kind)));
        }
    }
    std::erase_if(models.networks, [&](const train::LoadedNetwork& n) {
        return std::find(wanted.begin(), wanted.end(), n.kind) == wanted.end();
    });
    return {};
}

Result<void> runEval(const EvalOptions& o, GlobalOptions& global) {
    VKFACE_ASSIGN(const train::EvalSplit split, train::evalSplitByName(o.split));
    VKFACE_ASSIGN(const Precision precision, parsePrecision(o.precision));
    if (o.embedding != "tsne" && o.embedding != "pca") {
        return makeError(fmt::format("--embedding {}: use tsne or pca", o.embedding));
    }
    // A folder need not hold the networks left out.
    VKFACE_ASSIGN(const std::vector<face::NetworkKind> only, parseNetworks(o.networks));
    VKFACE_ASSIGN(train::ModelSet models, train::loadModels(o.model, only));
    if (!only.empty()) {
        VKFACE_TRY(keepNetworks(models, only, o.networks));
    }
    VKFACE_ASSIGN(const synth::Dataset dataset, synth::Dataset::open(o.dataset));
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    train::EvaluationOptions options;
    options.split = split;
    options.batch = o.batch;
    options.maxFrames = o.maxFrames;
    options.gate = {o.alpha, o.beta};
    options.precision = precision;
    // The total is known once the evaluation has chosen its frames, at its first report.
    std::optional<Progress> progress;
    options.progress = [&](std::uint64_t done, std::uint64_t total) {
        if (!progress) {
            progress.emplace("evaluating", total, "frames");
        }
        progress->update(done);
    };
    VKFACE_ASSIGN(const train::Evaluation evaluation, train::evaluate(*device, models, dataset, o.dataset, options));
    if (progress) {
        progress->finish();
    }
    fmt::print("{}", train::formatReport(evaluation));
    if (!o.json.empty()) {
        VKFACE_TRY(replaceFile(o.json, train::toJson(evaluation).dump(2) + "\n"));
        fmt::print("wrote {}\n", o.json);
    }
    if (!o.figures.empty()) {
        std::error_code ec;
        fs::create_directories(o.figures, ec);
        if (ec) {
            return makeError(fmt::format("--figures {}: cannot create the folder: {}", o.figures, ec.message()));
        }
        const fs::path strip = fs::path(o.figures) / fmt::format("sorted_{}.png", o.shape);
        VKFACE_ASSIGN(const train::StripFigure s,
                      train::writeSortedStrip(strip, dataset, evaluation, o.shape, o.strip));
        fmt::print("wrote {}: {} frames sorted by predicted {}\n", strip.string(), s.frames.size(), o.shape);
        train::EmbeddingOptions eo;
        eo.tsne = o.embedding == "tsne";
        const fs::path embedding = fs::path(o.figures) / fmt::format("embedding_{}.png", o.embedding);
        VKFACE_ASSIGN(const train::EmbeddingFigure e, train::writeEmbedding(embedding, dataset, evaluation, eo));
        std::string counts;
        for (const auto& [activity, n] : e.activities) {
            counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", n, activity);
        }
        fmt::print("wrote {}: {} of {} frames ({})\n", embedding.string(), e.method, e.points, counts);
    }
    return {};
}

void setupEval(CLI::App& cmd, GlobalOptions& global) {
    static EvalOptions o;
    cmd.description("Evaluate trained face networks on a dataset: mean absolute error per shape and per group, "
                    "neutral accuracy, the gate on neutral and expressive frames; optionally the figures");
    cmd.add_option("--model", o.model, "A folder with mouth.onnx, neutral.onnx and eye.onnx, or one .onnx file")
        ->required();
    cmd.add_option("--dataset", o.dataset, "The dataset folder (vkface synth)")->required();
    cmd.add_option("--split", o.split, "held-out, training or all")->capture_default_str();
    cmd.add_option("--json", o.json, "Write the figures as JSON to this file");
    cmd.add_option("--figures", o.figures, "Write the sorted frames and the embedding as PNGs into this folder");
    cmd.add_option("--shape", o.shape, "The weight the frames are sorted by")->capture_default_str();
    cmd.add_option("--strip", o.strip, "Frames in the sorted strip")->capture_default_str();
    cmd.add_option("--embedding", o.embedding, "tsne or pca")->capture_default_str();
    cmd.add_option("--batch", o.batch, "Frames per network run")->capture_default_str();
    cmd.add_option("--max-frames", o.maxFrames, "At most this many frames per camera, evenly spaced (0: all)")
        ->capture_default_str();
    cmd.add_option("--alpha", o.alpha, "The gate's alpha (Eq. 6)")->capture_default_str();
    cmd.add_option("--beta", o.beta, "The gate's beta (Eq. 6)")->capture_default_str();
    cmd.add_option("--networks", o.networks, "Evaluate only these of the model's networks, e.g. mouth,neutral");
    cmd.add_option("--precision", o.precision, "Weight storage: fp32, fp16 or int8")->capture_default_str();
    cmd.callback([&global] {
        if (Result<void> r = runEval(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(eval, setupEval);

} // namespace vkface::tools
