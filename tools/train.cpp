// vkface train: trains a face network on a dataset with the engine (train/trainer.hpp), with a progress line
// on a terminal, a held-out validation figure after every epoch, a checkpoint after every epoch, --resume from
// one, and Ctrl-C stopping cleanly with the last checkpoint kept.
#include "core/files.hpp"
#include "engine/onnx.hpp"
#include "tools/commands.hpp"
#include "tools/lib/progress.hpp"
#include "tools/lib/step_profile.hpp"
#include "tools/options.hpp"
#include "train/trainer.hpp"

#include <fmt/format.h>

#include <csignal>

namespace vkface::tools {

namespace {

namespace fs = std::filesystem;

struct TrainCommandOptions {
    std::vector<fs::path> datasets; // trained on together
    fs::path validation, output, checkpoint, resume;
    std::string network, config = "shipped";
    std::uint32_t epochs = 20, seed = 1;
    std::uint32_t stride = 1, validationStride = 1;
    std::uint32_t convLayers = 0; // 0: the configuration's
    std::string inputs;           // empty: the configuration's
    bool currentFrameOnly = false;
    bool rest = false;
    bool profile = false;
    std::string augment = "on";
    std::vector<double> rates{0.01, 0.0001};
    std::vector<std::string> segments; // empty: every frame
};

std::atomic<bool> gStop{false};
void onInterrupt(int) {
    gStop = true;
}

Result<train::SampleSet> load(const fs::path& folder, face::NetworkKind kind, const face::NetworkConfig& config,
                              train::SequenceFilter filter, std::uint32_t stride, const char* what,
                              const std::vector<std::string>& segments = {}) {
    VKFACE_ASSIGN(const synth::Dataset dataset, synth::Dataset::open(folder));
    Progress progress(fmt::format("decoding {}", what), 0, "frames");
    VKFACE_ASSIGN(train::SampleSet set,
                  train::loadSamples(
                      dataset, kind, config, filter, [&](std::uint64_t done, std::uint64_t) { progress.update(done); },
                      stride, segments));
    progress.finish();
    fmt::print("{}: {} samples from {} ({} frames decoded, {:.0f} MB)\n", what, set.size(), folder.string(),
               set.pixels.size() / set.frameBytes(), set.pixels.size() / 1e6);
    return set;
}

Result<void> runTrain(const GlobalOptions& global, const TrainCommandOptions& o) {
    train::TrainOptions options;
    VKFACE_ASSIGN(options.kind, face::kindByName(o.network));
    VKFACE_ASSIGN(options.config, face::configByName(o.config));
    if (o.convLayers) {
        options.config.convLayers = o.convLayers;
    }
    if (!o.inputs.empty()) {
        VKFACE_TRY(face::setInputSizes(options.config, o.inputs));
    }
    options.config.temporal = !o.currentFrameOnly;
    if (o.rest && options.kind != face::NetworkKind::Neutral) {
        return makeError(fmt::format("--rest is for the neutral network, not the {} network", o.network));
    }
    options.config.rest = o.rest;
    options.epochs = o.epochs;
    options.augment = o.augment == "on";
    options.firstRate = o.rates.at(0);
    options.lastRate = o.rates.at(1);
    options.seed = o.seed;
    options.checkpoint = o.checkpoint.empty()
                             ? (o.resume.empty() ? fs::path(o.output.string() + ".checkpoint") : o.resume)
                             : o.checkpoint;
    if (!o.resume.empty()) {
        VKFACE_ASSIGN(options.resume, train::readCheckpoint(o.resume));
        // The network trained so far decides the configuration.
        VKFACE_ASSIGN(options.config, face::networkConfig(options.resume->model));
        if (options.resume->state.epochsDone >= o.epochs) {
            return makeError(fmt::format("{} has {} epochs done already; give --epochs more than that to go on",
                                         o.resume.string(), options.resume->state.epochsDone));
        }
    }
    const bool heldOutOfTraining = o.validation.empty();
    if (heldOutOfTraining && o.datasets.size() > 1) {
        return makeError("with several training datasets, name the held-out one with --validation");
    }
    train::SampleSet training;
    for (std::size_t d = 0; d < o.datasets.size(); ++d) {
        VKFACE_ASSIGN(train::SampleSet part,
                      load(o.datasets[d], options.kind, options.config,
                           heldOutOfTraining ? train::SequenceFilter::Training : train::SequenceFilter::All, o.stride,
                           "training", o.segments));
        if (d == 0) {
            training = std::move(part);
        } else if (Result<void> r = train::appendSamples(training, std::move(part)); !r) {
            return makeError(fmt::format("{}: {}", o.datasets[d].string(), r.error().message));
        }
    }
    if (o.datasets.size() > 1) {
        fmt::print("training: {} samples from {} datasets\n", training.size(), o.datasets.size());
    }
    VKFACE_ASSIGN(const train::SampleSet validation,
                  load(heldOutOfTraining ? o.datasets.front() : o.validation, options.kind, options.config,
                       heldOutOfTraining ? train::SequenceFilter::HeldOut : train::SequenceFilter::All,
                       o.validationStride, "validation"));

    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    VKFACE_ASSIGN(std::unique_ptr<train::Trainer> trainer,
                  train::Trainer::create(*device, options, training, &validation));
    const train::TrainableNetwork& net = trainer->network();
    fmt::print("{} network, configuration {} ({}), {:.2f} M parameters, batch {}, {} batches an epoch, epochs {} to "
               "{}, augmentation {}, device {}\n",
               face::kindName(options.kind), options.config.preset, face::toJson(options.config),
               net.parameterCount() / 1e6, net.batch(), trainer->state().stepsPerEpoch, trainer->state().epochsDone + 1,
               options.epochs, options.augment ? "on" : "off", device->describe());
    fmt::print("checkpoints: {}\n", options.checkpoint.string());
    std::fflush(stdout);

    std::unique_ptr<Progress> progress;
    std::uint32_t shownEpoch = ~0u;
    float shownLoss = 0;
    gStop = false;
    std::signal(SIGINT, onInterrupt);
    std::signal(SIGTERM, onInterrupt);
    Result<bool> finished = trainer->run(
        [&](const train::StepReport& s) {
            if (s.epoch != shownEpoch) {
                progress = std::make_unique<Progress>(fmt::format("epoch {}/{}", s.epoch + 1, options.epochs),
                                                      s.batches * net.batch(), "samples");
                shownEpoch = s.epoch;
                shownLoss = s.loss;
            }
            shownLoss = 0.9f * shownLoss + 0.1f * s.loss;
            progress->update(s.batch * net.batch(), fmt::format("loss {:.5f}, rate {:.5f}", shownLoss, s.rate));
        },
        [&](const train::EpochReport& e) {
            if (progress) {
                progress->finish();
            }
            fmt::print("epoch {}/{}: training loss {:.5f}, {:.1f} s, {:.1f} samples/s; validation {}\n", e.epoch,
                       options.epochs, e.trainLoss, e.seconds, e.samplesPerSecond,
                       e.validation ? e.validation->summary() : "(none)");
            if (global.verbose) {
                fmt::print("  epoch {} time: staging {:.2f} s, steps {:.2f} s (recording {:.2f} s), loss readback "
                           "{:.2f} s; process CPU {:.2f} s ({:.1f} ms a batch)\n",
                           e.epoch, e.stagingSeconds, e.stepSeconds, e.recordSeconds, e.readbackSeconds, e.cpuSeconds,
                           1e3 * e.cpuSeconds / double(trainer->state().stepsPerEpoch));
            }
            std::fflush(stdout);
        },
        &gStop);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    progress.reset();
    VKFACE_TRY(finished);
    if (!*finished) {
        const std::uint32_t done = trainer->state().epochsDone;
        fmt::print("stopped in epoch {}; {}\n", done + 1,
                   done == 0 ? std::string("no epoch was finished, so there is no checkpoint to resume from")
                             : fmt::format("the checkpoint after epoch {} is in {}; go on with the same command and "
                                           "--resume {}",
                                           done, options.checkpoint.string(), options.checkpoint.string()));
        setExitCode(130);
        return {};
    }
    if (o.profile) {
        VKFACE_ASSIGN(std::unique_ptr<Profiler> profiler, Profiler::create(*device, 512, 1));
        VKFACE_TRY(trainer->profileStep(*profiler));
        fmt::print("{}", stepProfileTable(*profiler));
    }
    VKFACE_ASSIGN(const graph::Graph model, trainer->network().exportGraph());
    VKFACE_TRY(saveOnnx(model, o.output));
    fmt::print("wrote {}\n", o.output.string());
    return {};
}

void setupTrain(CLI::App& cmd, GlobalOptions& global) {
    auto o = std::make_shared<TrainCommandOptions>();
    cmd.description("Train a face network (mouth, neutral or eye) on a dataset with the engine");
    cmd.add_option("--dataset", o->datasets,
                   "The training dataset (vkface synth, or vkface dataset from-session); several (repeated or "
                   "comma-separated) are trained on together")
        ->required()
        ->delimiter(',');
    cmd.add_option("--network", o->network, "mouth, neutral or eye")
        ->required()
        ->check(CLI::IsMember({"mouth", "neutral", "eye"}));
    cmd.add_option("-o,--out,--output", o->output, "The trained model (ONNX)")->required()->check(outputPath());
    cmd.add_option("--config", o->config, "Network configuration: paper, small or shipped")->capture_default_str();
    cmd.add_option("--epochs", o->epochs, "Epochs in all")->capture_default_str()->check(CLI::Range(1, 10000));
    cmd.add_option("--seed", o->seed, "Seed of the initial weights and the shuffling")->capture_default_str();
    cmd.add_option("--validation", o->validation,
                   "Held-out dataset validated on after every epoch (default: the training dataset's held-out "
                   "sequences, the rest being trained on)");
    cmd.add_option("--checkpoint", o->checkpoint,
                   "Folder of the checkpoint written after every epoch (default: MODEL.onnx.checkpoint, or the "
                   "--resume folder)");
    cmd.add_option("--resume", o->resume, "Continue from this checkpoint folder");
    cmd.add_option("--augment", o->augment,
                   "The paper's data augmentation on the device (shifts, rotations, rescaling, brightness, contrast, "
                   "noise)")
        ->capture_default_str()
        ->check(CLI::IsMember({"on", "off"}));
    cmd.add_option("--learning-rate", o->rates,
                   "AdaGrad's learning rate at the first and the last step (geometric between; the paper's 0.01 "
                   "0.0001)")
        ->expected(2)
        ->delimiter(',')
        ->capture_default_str()
        ->check(CLI::Range(1e-8, 1.0));
    cmd.add_option("--stride", o->stride, "Train on every n-th frame of each sequence")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    cmd.add_option("--validation-stride", o->validationStride, "Validate on every n-th frame of each sequence")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    cmd.add_option("--conv-layers", o->convLayers,
                   "Convolutions per tower, 1 to 3 (the paper's Figure 15; default: "
                   "the configuration's)")
        ->check(CLI::Range(1, 3));
    cmd.add_option("--inputs", o->inputs,
                   "The large and small inputs' sizes, WxH,WxH (default: the configuration's, e.g. 40x35,20x18 "
                   "for shipped); three convolutions per tower need larger ones");
    cmd.add_option("--segments", o->segments,
                   "Train only on frames in script segments of these kinds, e.g. expression,neutral or "
                   "sentence,neutral (the paper's Table 1; default: every frame)")
        ->delimiter(',')
        ->check(CLI::IsMember(train::segmentKinds()));
    cmd.add_flag("--profile", o->profile,
                 "After training, time each kernel of one more step (timestamps; the weights stay as trained)");
    cmd.add_flag("--current-frame-only", o->currentFrameOnly,
                 "Expression networks on frame t alone, without t-k (the paper's Figure 13)");
    cmd.add_flag("--rest", o->rest,
                 "The neutral network also on frame t minus the wearer's rest (a neutral frame of the same "
                 "sequence near t while training; live, a running mean of the frames it calls neutral)");
    cmd.callback([o, &global] {
        if (Result<void> r = runTrain(global, *o); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(train, setupTrain);

} // namespace vkface::tools
