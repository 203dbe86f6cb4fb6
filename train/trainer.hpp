// The training loop (the paper's Section 5 recipe): mini-batches of 64 samples shuffled by a seeded RNG each
// epoch (the last partial batch of an epoch left out), the L2 loss for expression networks and the logistic
// loss for the neutral network, AdaGrad with a learning rate from 0.01 to 0.0001 over all the steps
// (ops::learningRateAt), a validation on held-out samples after every epoch, and a checkpoint after every
// epoch (checkpoint.hpp). Resuming from a checkpoint continues exactly: the same weights, optimizer state,
// schedule position and shuffling as if training had not stopped.
#pragma once

#include "engine/profiler.hpp"
#include "train/checkpoint.hpp"
#include "train/samples.hpp"

#include <atomic>
#include <optional>

namespace vkface::train {

struct TrainOptions {
    face::NetworkKind kind = face::NetworkKind::MouthExpression;
    face::NetworkConfig config;
    std::uint32_t epochs = 20;
    std::uint32_t seed = 1; // initial weights (face::buildNetwork) and shuffling
    std::uint32_t batch = 64;
    double firstRate = 0.01, lastRate = 0.0001;
    bool augment = true;              // the paper's data augmentation (samples.hpp), drawn from the shuffling RNG
    std::filesystem::path checkpoint; // folder written after each epoch; empty: none
    std::optional<Checkpoint> resume; // continue from this
};

// A network's error on a sample set: mean absolute error of the weights (clamped to [0, 1], as the rig
// takes them) per output, or for the neutral network the accuracy of the expressive/neutral decision.
struct Validation {
    face::NetworkKind kind = face::NetworkKind::MouthExpression;
    std::size_t samples = 0;
    double meanLoss = 0;                                // the training loss on these samples
    double meanAbsoluteError = 0;                       // over all outputs (neutral: of the sigmoid)
    std::vector<double> absoluteError;                  // per output
    std::vector<std::pair<std::string, double>> groups; // per rig group (speech, tongue, FACS, eye)
    double accuracy = 0;                                // neutral only
    std::string summary() const;                        // "MAE 0.031 (speech 0.03, ...)" or "accuracy 97.1%"
};

// Runs the network over every sample of `set` (forward only).
Result<Validation> validate(DeviceContext& device, TrainableNetwork& network, const SampleSet& set);

struct StepReport {
    std::uint32_t epoch = 0; // 0-based
    std::uint64_t batch = 0, batches = 0;
    float loss = 0;
    double rate = 0;
};

struct EpochReport {
    std::uint32_t epoch = 0; // 1-based: epochs done
    double trainLoss = 0;    // mean over the epoch's batches
    double seconds = 0;
    double samplesPerSecond = 0;
    // Where the epoch's wall time went (validation and checkpoint not included): the host's staging of the
    // batches (gathering frames and targets, their upload, augmentation parameters), recording and running the
    // steps, reading the loss back; and the process's CPU time over the same span (every thread, the driver's too).
    double stagingSeconds = 0, stepSeconds = 0, readbackSeconds = 0, cpuSeconds = 0;
    double recordSeconds = 0; // of stepSeconds: recording the steps' command buffers (the device idle meanwhile)
    std::optional<Validation> validation;
};

class Trainer {
public:
    // The network comes from options.resume, else from face::buildNetwork(kind, config, seed).
    static Result<std::unique_ptr<Trainer>> create(DeviceContext& device, const TrainOptions& options,
                                                   const SampleSet& training, const SampleSet* validation);
    // Trains up to options.epochs (from the checkpoint's epoch when resuming); `stop` is read between batches:
    // once set, the epoch in progress is abandoned (the last checkpoint stays) and run() returns false.
    Result<bool> run(const std::function<void(const StepReport&)>& onStep,
                     const std::function<void(const EpochReport&)>& onEpoch, const std::atomic<bool>* stop = nullptr);

    // One more step on the first batch of the training samples with `profiler` timing its dispatches (slot 0), at
    // learning rate 0: the weights stay as trained; AdaGrad's accumulators take the step's gradients (after the
    // last checkpoint, which keeps them as they were).
    Result<void> profileStep(Profiler& profiler);

    TrainableNetwork& network() { return *network_; }
    const TrainingState& state() const { return state_; }
    const std::vector<EpochReport>& history() const { return history_; }

private:
    Trainer() = default;
    DeviceContext* device_ = nullptr;
    TrainOptions options_;
    const SampleSet* training_ = nullptr;
    const SampleSet* validation_ = nullptr;
    std::unique_ptr<TrainableNetwork> network_;
    std::optional<BatchSource> source_;
    TrainingState state_;
    std::vector<EpochReport> history_;
};

} // namespace vkface::train
