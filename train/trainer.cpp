#include "train/trainer.hpp"

#include "engine/recorder.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include <time.h>

namespace vkface::train {

namespace {

std::string rngText(const std::mt19937_64& rng) {
    std::ostringstream s;
    s << rng;
    return s.str();
}

double processCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Result<std::mt19937_64> rngFromText(const std::string& text) {
    std::mt19937_64 rng;
    std::istringstream s(text);
    s >> rng;
    if (!s) {
        return makeError("the checkpoint's shuffling state is not valid");
    }
    return rng;
}

// Records `work` into one command buffer and runs it; adds the recording's wall time to `recordSeconds`.
Result<void> submit(DeviceContext& device, DescriptorArena& arena, const std::function<void(Recorder&)>& work,
                    std::string_view what, double* recordSeconds = nullptr) {
    arena.reset();
    Result<void> recorded;
    VKFACE_TRY(device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            const auto start = std::chrono::steady_clock::now();
            Recorder r(device, cmd, arena);
            work(r);
            recorded = r.finish();
            if (recordSeconds) {
                *recordSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            }
        },
        what));
    return recorded;
}

// buildNetwork's He-initialised output layer starts with outputs of several units for inputs in [0, 1]: the
// first steps' gradients would then fill AdaGrad's accumulators, leaving every later step small. The output
// layer starts instead near zero weights and with the training targets' mean as its bias (the logit of the mean
// for the neutral network), where the loss is already that of the best constant.
void startOutputsAtTheMean(graph::Graph& g, const SampleSet& training) {
    std::vector<double> mean(training.outputs, 0.0);
    for (std::size_t i = 0; i < training.size(); ++i) {
        for (std::uint32_t o = 0; o < training.outputs; ++o) {
            mean[o] += training.target(i)[o] / static_cast<double>(training.size());
        }
    }
    const bool logit = g.outputs.at(0).name == face::networkOutput(face::NetworkKind::Neutral);
    for (float& w : g.initializers.at("fc3.weight").values) {
        w *= 0.01f;
    }
    std::vector<float>& bias = g.initializers.at("fc3.bias").values;
    for (std::size_t o = 0; o < bias.size() && o < mean.size(); ++o) {
        const double m = std::clamp(mean[o], 0.01, 0.99);
        bias[o] = static_cast<float>(logit ? std::log(m / (1 - m)) : mean[o]);
    }
}

} // namespace

std::string Validation::summary() const {
    if (kind == face::NetworkKind::Neutral) {
        return fmt::format("accuracy {:.2f}% (MAE of the sigmoid {:.4f}) on {} samples", 100 * accuracy,
                           meanAbsoluteError, samples);
    }
    std::string s = fmt::format("MAE {:.4f} (", meanAbsoluteError);
    for (std::size_t i = 0; i < groups.size(); ++i) {
        s += fmt::format("{}{} {:.4f}", i ? ", " : "", groups[i].first, groups[i].second);
    }
    return s + fmt::format(") on {} samples", samples);
}

Result<Validation> validate(DeviceContext& device, TrainableNetwork& network, const SampleSet& set) {
    VKFACE_ASSIGN(BatchSource source, BatchSource::create(device, network, set));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device, "evaluation"));
    Validation e;
    e.kind = network.kind();
    e.samples = set.size();
    const std::uint32_t outputs = network.outputs();
    e.absoluteError.assign(outputs, 0.0);
    std::uint64_t correct = 0;
    double loss = 0;
    std::vector<std::uint32_t> batch;
    for (std::size_t first = 0; first < set.size(); first += network.batch()) {
        batch.resize(std::min<std::size_t>(network.batch(), set.size() - first));
        std::iota(batch.begin(), batch.end(), static_cast<std::uint32_t>(first));
        VKFACE_TRY(source.stage(batch));
        VKFACE_TRY(submit(
            device, arena,
            [&](Recorder& r) {
                source.record(r);
                network.recordForward(r);
            },
            "an evaluation batch"));
        VKFACE_ASSIGN(const std::vector<float> y, network.output().download());
        for (std::size_t i = 0; i < batch.size(); ++i) {
            const std::span<const float> target = set.target(batch[i]);
            for (std::uint32_t o = 0; o < outputs; ++o) {
                const double v = y[i * outputs + o];
                if (e.kind == face::NetworkKind::Neutral) {
                    const double p = 1.0 / (1.0 + std::exp(-v));
                    correct += (v > 0) == (target[o] > 0.5f);
                    e.absoluteError[o] += std::abs(p - target[o]);
                    loss += std::max(v, 0.0) - v * target[o] + std::log1p(std::exp(-std::abs(v)));
                } else {
                    e.absoluteError[o] += std::abs(std::clamp(v, 0.0, 1.0) - target[o]);
                    loss += (v - target[o]) * (v - target[o]);
                }
            }
        }
    }
    const double n = static_cast<double>(std::max<std::size_t>(set.size(), 1));
    for (double& a : e.absoluteError) {
        a /= n;
    }
    e.meanAbsoluteError = std::accumulate(e.absoluteError.begin(), e.absoluteError.end(), 0.0) / outputs;
    e.meanLoss = loss / (n * outputs);
    e.accuracy = static_cast<double>(correct) / n;
    if (e.kind != face::NetworkKind::Neutral) {
        const auto shapes = e.kind == face::NetworkKind::MouthExpression ? rig::lowerFace() : rig::eyeRegion();
        for (rig::Group g : {rig::Group::Speech, rig::Group::Tongue, rig::Group::FacsMouth, rig::Group::Eye}) {
            double sum = 0;
            int count = 0;
            for (std::size_t o = 0; o < shapes.size(); ++o) {
                if (shapes[o].group == g) {
                    sum += e.absoluteError[o];
                    ++count;
                }
            }
            if (count) {
                e.groups.emplace_back(rig::groupName(g), sum / count);
            }
        }
    }
    return e;
}

Result<std::unique_ptr<Trainer>> Trainer::create(DeviceContext& device, const TrainOptions& options,
                                                 const SampleSet& training, const SampleSet* validation) {
    std::unique_ptr<Trainer> t(new Trainer());
    t->device_ = &device;
    t->options_ = options;
    t->training_ = &training;
    t->validation_ = validation;
    if (training.size() == 0) {
        return makeError("no training samples");
    }
    graph::Graph graph;
    if (options.resume) {
        const Checkpoint& c = *options.resume;
        if (c.state.kind != options.kind) {
            return makeError(fmt::format("{} holds a {} network, not the {} network asked for", c.modelFile.string(),
                                         face::kindName(c.state.kind), face::kindName(options.kind)));
        }
        graph = c.model;
        t->state_ = c.state;
    } else {
        VKFACE_ASSIGN(graph, face::buildNetwork(options.kind, options.config, options.seed));
        startOutputsAtTheMean(graph, training);
        t->state_.kind = options.kind;
        t->state_.seed = options.seed;
        t->state_.rng = rngText(std::mt19937_64(options.seed));
    }
    t->state_.epochs = options.epochs;
    VKFACE_ASSIGN(t->network_, TrainableNetwork::create(device, graph, options.batch));
    if (options.resume) {
        VKFACE_TRY(t->network_->setAccumulators(t->state_.accumulators));
    }
    const std::uint64_t steps = std::max<std::uint64_t>(training.size() / options.batch, 1);
    if (options.resume && t->state_.stepsPerEpoch != steps) {
        return makeError(fmt::format("{} was trained with {} batches an epoch; this dataset gives {}: resume on the "
                                     "dataset it was trained on",
                                     options.resume->modelFile.string(), t->state_.stepsPerEpoch, steps));
    }
    t->state_.stepsPerEpoch = steps;
    VKFACE_ASSIGN(t->source_, BatchSource::create(device, *t->network_, training, options.augment));
    return t;
}

Result<void> Trainer::profileStep(Profiler& profiler) {
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(*device_, "profiled training step"));
    std::mt19937_64 rng(state_.seed);
    std::vector<std::uint32_t> batch(std::min<std::size_t>(network_->batch(), training_->size()));
    std::iota(batch.begin(), batch.end(), 0u);
    VKFACE_TRY(source_->stage(batch, &rng));
    Result<void> recorded;
    VKFACE_TRY(device_->submitAndWait(
        [&](VkCommandBuffer cmd) {
            Recorder r(*device_, cmd, arena, &profiler);
            profiler.begin(cmd, 0);
            source_->record(r);
            network_->recordForward(r);
            network_->recordBackward(r);
            network_->recordUpdate(r, 0.0f);
            recorded = r.finish();
        },
        "a profiled training step"));
    VKFACE_TRY(recorded);
    VKFACE_ASSIGN(const bool collected, profiler.collect(0));
    if (!collected) {
        return makeError("the profiled training step's timestamps are not available");
    }
    return {};
}

Result<bool> Trainer::run(const std::function<void(const StepReport&)>& onStep,
                          const std::function<void(const EpochReport&)>& onEpoch, const std::atomic<bool>* stop) {
    VKFACE_ASSIGN(std::mt19937_64 rng, rngFromText(state_.rng));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(*device_, "training"));
    const std::uint32_t batch = network_->batch();
    const std::uint64_t totalSteps = std::uint64_t(options_.epochs) * state_.stepsPerEpoch;
    std::vector<std::uint32_t> order(training_->size());
    while (state_.epochsDone < options_.epochs) {
        const auto start = std::chrono::steady_clock::now();
        const double cpuStart = processCpuSeconds();
        EpochReport report;
        std::iota(order.begin(), order.end(), 0u);
        std::shuffle(order.begin(), order.end(), rng);
        double lossSum = 0;
        for (std::uint64_t b = 0; b < state_.stepsPerEpoch; ++b) {
            if (stop && stop->load()) {
                return false;
            }
            const std::size_t first = b * batch;
            auto spanStart = std::chrono::steady_clock::now();
            VKFACE_TRY(source_->stage(
                std::span(order).subspan(first, std::min<std::size_t>(batch, order.size() - first)), &rng));
            report.stagingSeconds += secondsSince(spanStart);
            spanStart = std::chrono::steady_clock::now();
            const double rate = ops::learningRateAt(state_.step, totalSteps, options_.firstRate, options_.lastRate);
            VKFACE_TRY(submit(
                *device_, arena,
                [&](Recorder& r) {
                    source_->record(r);
                    network_->recordForward(r);
                    network_->recordBackward(r);
                    network_->recordUpdate(r, static_cast<float>(rate));
                },
                "a training step", &report.recordSeconds));
            report.stepSeconds += secondsSince(spanStart);
            spanStart = std::chrono::steady_clock::now();
            VKFACE_ASSIGN(const std::vector<float> loss, network_->loss().download());
            report.readbackSeconds += secondsSince(spanStart);
            if (!std::isfinite(loss[0])) {
                return makeError(fmt::format("the loss became {} at step {} (epoch {}): lower the learning rate or "
                                             "check the data",
                                             loss[0], state_.step, state_.epochsDone + 1));
            }
            lossSum += loss[0];
            ++state_.step;
            if (onStep) {
                onStep({.epoch = state_.epochsDone,
                        .batch = b + 1,
                        .batches = state_.stepsPerEpoch,
                        .loss = loss[0],
                        .rate = rate});
            }
        }
        report.epoch = ++state_.epochsDone;
        report.trainLoss = lossSum / static_cast<double>(state_.stepsPerEpoch);
        report.seconds = secondsSince(start);
        report.cpuSeconds = processCpuSeconds() - cpuStart;
        report.samplesPerSecond = static_cast<double>(state_.stepsPerEpoch * batch) / report.seconds;
        if (validation_) {
            VKFACE_ASSIGN(report.validation, validate(*device_, *network_, *validation_));
        }
        state_.rng = rngText(rng);
        if (!options_.checkpoint.empty()) {
            VKFACE_ASSIGN(state_.accumulators, network_->accumulators());
            VKFACE_ASSIGN(const graph::Graph model, network_->exportGraph());
            VKFACE_TRY(writeCheckpoint(options_.checkpoint, model, state_));
            state_.accumulators.clear();
        }
        history_.push_back(report);
        if (onEpoch) {
            onEpoch(report);
        }
    }
    return true;
}

} // namespace vkface::train
