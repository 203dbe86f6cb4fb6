// vkface model info FILE: what a model is (inputs, outputs with their blendshape names, ops, parameters, work
// and device memory). vkface model init: writes a randomly initialised network of a chosen configuration.
// vkface model fc: writes a stack of fully connected layers of given sizes, to time a layer shape that no face
// network has with `vkface bench --model` (and to tune it with --tune).
#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "face/networks.hpp"
#include "tools/commands.hpp"
#include "tools/lib/bench_report.hpp"
#include "tools/lib/fc_stack.hpp"
#include "tools/options.hpp"

#include <fmt/format.h>
#include <map>

namespace vkface::tools {

namespace {

std::string dimsText(const std::vector<std::int64_t>& dims) {
    std::string s;
    for (std::size_t i = 0; i < dims.size(); ++i) {
        s += (i ? " x " : "") + (i == 0 ? std::string("N") : std::to_string(dims[i]));
    }
    return s;
}

struct InfoOptions {
    std::string path;
    std::string precision = "fp32";
    bool noDevice = false;
};

Result<void> info(const GlobalOptions& global, const InfoOptions& o) {
    VKFACE_ASSIGN(graph::Graph g, loadOnnx(o.path));
    VKFACE_TRY(g.validate());
    fmt::print("model: {} ({})\n", o.path, g.name.empty() ? "unnamed graph" : g.name);
    if (auto kind = g.metadata.find(graph::kMetaNetwork); kind != g.metadata.end()) {
        fmt::print("network: {}\n", kind->second);
    }
    if (auto config = g.metadata.find(graph::kMetaConfig); config != g.metadata.end()) {
        fmt::print("configuration: {}\n", config->second);
    }
    fmt::print("inputs:\n");
    for (const graph::ValueInfo& in : g.inputs) {
        fmt::print("  {:<24} {}\n", in.name, dimsText(in.dims));
    }
    VKFACE_ASSIGN(plan::Plan shapes, plan::planNetwork(g, 1));
    fmt::print("outputs:\n");
    for (std::size_t i = 0; i < g.outputs.size(); ++i) {
        fmt::print("  {:<24} {}\n", g.outputs[i].name, dimsText(shapes.values[shapes.outputValues[i]].dims));
    }
    if (auto names = g.metadata.find(graph::kMetaOutputNames); names != g.metadata.end()) {
        const auto list = graph::splitNames(names->second);
        fmt::print("output names ({}): {}\n", list.size(), names->second);
    }
    std::map<std::string, int> ops;
    for (const graph::Node& n : g.nodes) {
        ++ops[n.op];
    }
    std::string opText;
    for (const auto& [op, count] : ops) {
        opText += fmt::format("{}{} x{}", opText.empty() ? "" : ", ", op, count);
    }
    fmt::print("ops ({} nodes): {}\n", g.nodes.size(), opText);
    fmt::print("parameters: {} ({:.1f} M; {} as fp32)\n", g.parameterCount(), g.parameterCount() / 1e6,
               formatBytes(g.parameterCount() * 4));
    fmt::print("compiled: {} kernel steps\n", shapes.steps.size());
    if (o.noDevice) {
        return {};
    }
    VKFACE_ASSIGN(Precision precision, parsePrecision(o.precision));
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no device");
    }
    NetworkOptions options;
    options.precision = precision;
    VKFACE_ASSIGN(std::unique_ptr<Network> net, Network::create(*device, g, options));
    const NetworkMemory m = net->memory();
    fmt::print("work: {:.3f} GFLOP per frame (batch 1)\n", net->flops() / 1e9);
    fmt::print("device memory on {} with {} weights: {} (weights {}, activations {}, inputs and outputs {})\n",
               device->info().name, o.precision, formatBytes(m.total()), formatBytes(m.weights),
               formatBytes(m.activations), formatBytes(m.io));
    return {};
}

struct InitOptions {
    std::string network = "mouth";
    std::string config = "paper";
    std::string out;
    std::uint32_t seed = 1;
    std::uint32_t frameOffset = 0;
    bool sharedTowers = false;
};

Result<void> init(const InitOptions& o) {
    VKFACE_ASSIGN(face::NetworkKind kind, face::kindByName(o.network));
    VKFACE_ASSIGN(face::NetworkConfig config, face::configByName(o.config));
    config.sharedTowers = o.sharedTowers;
    if (o.frameOffset) {
        config.frameOffset = o.frameOffset;
    }
    VKFACE_ASSIGN(graph::Graph g, face::buildNetwork(kind, config, o.seed));
    VKFACE_TRY(saveOnnx(g, o.out));
    fmt::print("wrote {}: {} network, {} configuration, {:.1f} M parameters (seed {})\n", o.out, o.network, o.config,
               g.parameterCount() / 1e6, o.seed);
    return {};
}

struct FcOptions {
    std::vector<std::uint32_t> sizes;
    std::string out;
    std::uint32_t seed = 1;
};

Result<void> writeFullyConnected(const FcOptions& o) {
    VKFACE_ASSIGN(graph::Graph g, fullyConnectedStack(o.sizes, o.seed));
    VKFACE_TRY(saveOnnx(g, o.out));
    std::string sizes;
    for (std::uint32_t n : o.sizes) {
        sizes += fmt::format("{}{}", sizes.empty() ? "" : " -> ", n);
    }
    fmt::print("wrote {}: fully connected layers {}, {:.1f} M parameters (seed {})\n", o.out, sizes,
               g.parameterCount() / 1e6, o.seed);
    return {};
}

void setupModel(CLI::App& cmd, GlobalOptions& global) {
    cmd.description("Inspect or create network models (ONNX)");
    cmd.require_subcommand(1);
    auto io = std::make_shared<InfoOptions>();
    CLI::App* infoCmd = cmd.add_subcommand("info", "Inputs, outputs, ops, parameters and device memory of a model");
    infoCmd->add_option("file", io->path, "An ONNX model")->required();
    infoCmd->add_option("--precision", io->precision, "Weight storage for the memory figure: fp32 or fp16")
        ->capture_default_str();
    infoCmd->add_flag("--no-device", io->noDevice, "Skip compiling on the device (no memory figure)");
    infoCmd->callback([io, &global] {
        if (Result<void> r = info(global, *io); !r && exitCode() == 0) {
            fail(r.error().message);
        }
    });
    auto in = std::make_shared<InitOptions>();
    CLI::App* initCmd = cmd.add_subcommand("init", "Write a randomly initialised network of the paper's shape");
    initCmd->add_option("--network", in->network, "mouth, neutral or eye")->capture_default_str();
    initCmd->add_option("--config", in->config, "paper (32 filters) or small")->capture_default_str();
    initCmd->add_option("-o,--out", in->out, "The ONNX file to write")->required()->check(outputPath());
    initCmd->add_option("--seed", in->seed, "Seed of the random weights")
        ->capture_default_str()
        ->check(countIn(0, 4294967295));
    initCmd->add_option("--frame-offset", in->frameOffset, "k, the offset of the second frame (default 3)")
        ->check(countIn(1, 1000));
    initCmd->add_flag("--shared-towers", in->sharedTowers, "Share tower weights between frames t and t-k");
    initCmd->callback([in] {
        if (Result<void> r = init(*in); !r) {
            fail(r.error().message);
        }
    });

    auto fc = std::make_shared<FcOptions>();
    CLI::App* fcCmd = cmd.add_subcommand(
        "fc", "Write fully connected layers of given sizes (ReLU between), to time a layer shape with `bench --model`");
    fcCmd->add_option("--sizes", fc->sizes, "Input features, then each layer's outputs: 1536,1000 or 2040,1000,50")
        ->required()
        ->delimiter(',')
        ->check(countIn(1, 1'000'000));
    fcCmd->add_option("-o,--out", fc->out, "The ONNX file to write")->required()->check(outputPath());
    fcCmd->add_option("--seed", fc->seed, "Seed of the random weights")
        ->capture_default_str()
        ->check(countIn(0, 4294967295));
    fcCmd->callback([fc] {
        if (Result<void> r = writeFullyConnected(*fc); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(model, setupModel);

} // namespace vkface::tools
