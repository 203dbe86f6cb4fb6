// The running system behind `vkface run`: frames from the sources (sources.hpp) through the face model
// (face/face_model.hpp) to the renderer and the sinks.
//
// Clocks: with paced sources, each camera has a thread of its own that hands its frames to inference
// through a one-frame mailbox (latest_frame.hpp): the newest frame wins, a frame older than one period of
// its stream when inference comes to it is dropped as late, and both are counted; nothing is queued. Each
// camera has an inference thread of its own too: the mouth step (preprocessing, ring, expression and neutral
// networks, gate: weights 0..49) per mouth frame, the eye step (preprocessing, ring, eye network: weights
// 50..56) per eye frame. The eye's step runs on a second queue or device of its own where one can be opened
// (PipelineOptions::eyeApart, device_stage.hpp), so that it does not wait behind the mouth's step or a render;
// its weights reach the renderer's weight buffer at the next mouth step. The IMU thread feeds the orientation
// filter.
//
// Per frame of either camera, its step's part of the weights (copied to the host inside the step) makes a
// record of all 57 for the sinks (weight_output.hpp; CSV, OSC, UDP: each on its own thread, with a bounded
// queue that drops), so the eye's weights leave at the eye's rate. Per mouth frame, a render job (the head's
// rotation, the host's copy of the weights when smoothing or a remap changed them, the camera image for the
// video) goes to the render thread (the calling thread, which also runs the window and the status line)
// through a mailbox where the newest job wins: the avatar is drawn from the model's weight buffer in place,
// and inference never waits for it: the render takes its turn on the device after inference's steps
// (inference_first.hpp: the mouth's, and the eye's when it shares the queue). The rendered frame goes to the video
// sink's queue, whose thread runs at a lower CPU priority.
//
// With unpaced sources (--fast) every frame is read in turn on the calling thread: the eye frames captured up
// to each mouth frame, each through the eye step, the IMU samples, then the mouth frame, rendered before the
// next is read, so that the video has every frame.
//
// A camera gap (lost and back, or more than k frame periods without a frame) starts that camera's ring of past
// frames afresh (camera_history.hpp), so that no stale frame is taken as I^(t-k).
//
// Faults: a lost device (VK_ERROR_DEVICE_LOST, from any stage) moves the model and the renderer to a fresh
// lavapipe device, with a message (stage_guard.hpp); the frame it was lost with is not run. A camera that
// disappears shows in the status and resumes when capture's reconnection brings it back.
#pragma once

#include "engine/device.hpp"
#include "face/face_model.hpp"
#include "live/clock.hpp"
#include "live/controls.hpp"
#include "live/sinks.hpp"
#include "live/sources.hpp"
#include "live/stats.hpp"
#include "renderer/scene.hpp"

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vkface::live {

// Smoothing and range remap of the weights, applied before the sinks and the renderer see them; `smoothing`
// says whether the user has smoothing on. Called for each frame run with the part it brought (the rest of
// `weights` is unused) and that frame's capture time, in seconds; each part's calls come in its frames' order,
// so a filter with state keeps it per part.
using OutputFilter = std::function<void(RigWeights& weights, double timeSeconds, bool smoothing, WeightPart part)>;

struct RenderSpec {
    std::string avatar = "reference"; // or a .gltf/.glb file, retargeted from the rig
    std::filesystem::path mapping;    // a glTF avatar's target-name mapping (renderer/retarget.hpp); may be empty
    renderer::ViewKind view = renderer::ViewKind::Front;
    std::uint32_t width = 640;
    std::uint32_t height = 480;
};

struct VideoSpec {
    std::filesystem::path path; // .mp4, .avi or .mkv; empty: no video
    bool besideCamera = true;   // the mouth camera's image to the right of the avatar
    double fps = 30;
};

// The device work of one frame, for PipelineOptions::injectFault.
enum class PipelineStage { Mouth, Eye, Render };

struct PipelineOptions {
    DeviceOptions device; // the device asked for; lavapipe if it cannot be used or is lost
    Precision precision = Precision::Int8;
    // The networks; called again when a lost device moves the model to lavapipe.
    std::function<Result<face::FaceNetworks>()> networks;
    RenderSpec render;
    VideoSpec video;
    bool window = false; // the avatar in a window too, with the keyboard controls (live_window.hpp)
    std::uint32_t windowWidth = 800, windowHeight = 600;
    OutputFilter filter;  // may be empty
    double seconds = 0;   // stop after this much of the source's time; 0: when the sources end
    double mouthFps = 30; // the streams' rates: a frame older than one period when taken is late
    double eyeFps = 60;
    // The eye's step on a second queue or device of its own, so that it does not wait behind renders
    // (device_stage.hpp); false: on the one queue, with the mouth's and the render's.
    bool eyeApart = true;
    std::size_t sinkQueue = 32;                     // items each sink may have waiting before the next is dropped
    const Clock* clock = nullptr;                   // default: systemClock()
    double statusSeconds = 1;                       // how often `status` is called
    std::function<void(const std::string&)> status; // the status line
    std::function<void(const std::string&)> say;    // messages: device fallback, camera lost and back
    // For tests of the fault paths: called before each stage's device work with the stage and the frames it
    // ran before; an error returned is that stage's (VK_ERROR_DEVICE_LOST: a lost device). Empty in use.
    std::function<Result<void>(PipelineStage stage, std::uint64_t frame)> injectFault;
};

struct StreamFigures {
    std::string name;
    bool present = false;
    std::uint64_t arrived = 0;    // frames the source delivered
    std::uint64_t processed = 0;  // frames inference ran
    std::uint64_t superseded = 0; // replaced by a newer frame before inference took them
    std::uint64_t late = 0;       // older than one period when inference came to them
    std::uint64_t mismatched = 0; // of another size or format than the model was made for
    std::uint64_t restarts = 0;   // times the ring of past frames started afresh after a gap
    capture::SourceStats source;  // the source's own counts: frames lost by the camera, gaps, reconnects
    double fps = 0;               // processed per second after the warm-up (RunSummary::runSeconds)
};

struct SinkFigures {
    std::string name;
    std::uint64_t written = 0;
    std::uint64_t dropped = 0;
    std::optional<std::string> error;
};

struct RunSummary {
    std::string device;
    std::string eyePath;            // where the eye's step ran (device_stage.hpp)
    std::vector<std::string> notes; // fallbacks and other things the user must know
    std::uint64_t deviceLosses = 0; // devices lost mid-run, each replaced by a fresh lavapipe device
    double wallSeconds = 0;
    double sourceSeconds = 0; // capture time from the first processed mouth frame to the last
    double cpuSeconds = 0;
    // From the end of the warm-up (the networks' pipelines made and their commands recorded, seconds of CPU on
    // lavapipe) to the end: what the streams' rates and the CPU share are taken over.
    double runSeconds = 0;
    double runCpuSeconds = 0;
    double cpuShare = 0; // of the machine while running: runCpuSeconds / (runSeconds x cores)
    unsigned cores = 0;
    StreamFigures mouth, eye;
    std::uint64_t imuSamples = 0;
    LatencySummary wait;                 // arrival to inference start
    LatencySummary inference;            // the mouth step: its frame's upload, preprocessing, networks, gate
    LatencySummary eyeStep;              // the eye step likewise
    LatencySummary readback;             // the weights to the host
    LatencySummary render;               // the avatar, with its readback (on the render thread)
    std::uint64_t renderSuperseded = 0;  // render jobs replaced by a newer one before the renderer took them
    std::uint64_t renderYields = 0;      // renders that waited for inference's steps first (inference_first.hpp)
    std::uint64_t renderYieldLimits = 0; // of those, renders that went ahead after the longest wait
    LatencySummary toSinks;              // arrival to the weights offered to the sinks
    LatencySummary endToEnd;    // a mouth frame's arrival to its weights sent (sinks that send), else to the sinks
    LatencySummary eyeEndToEnd; // an eye frame's likewise
    bool endToEndSent = false;
    std::uint64_t records = 0;         // weight records made (one per frame run of either camera)
    std::vector<SinkFigures> sinks;    // the weight sinks, then the video
    std::uint64_t windowFrames = 0;    // frames presented in the window
    std::optional<ErrorSummary> error; // against the source's truth
};

std::string formatSummary(const RunSummary& summary);
std::string summaryJson(const RunSummary& summary);

// Runs until the sources end, options.seconds of source time pass, or `stop` becomes true. An error when a
// source fails for good, the model cannot be made, or the device fails (other than a loss that lavapipe
// takes over). A sink that fails is left out for the rest of the run; its error is in the summary (SinkFigures::error).
Result<RunSummary> runPipeline(LiveSources& sources, std::vector<std::unique_ptr<WeightSink>> sinks,
                               const PipelineOptions& options, Controls& controls, const std::atomic<bool>& stop);

} // namespace vkface::live
