// vkface bench-synth: how fast datasets are written. Renders a moving face (every mouth shape and the blinks
// in turn, the head turning) through the synthetic headset at the stored sizes into a dataset, checks the
// dataset reads back whole, then repeats and prints the median frames per second of each camera alone and
// of both together, with the device named.
#include "tools/commands.hpp"

#include "rig/rig.hpp"
#include "synth/dataset.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sys/resource.h>
#include <unistd.h>

namespace vkface::tools {

namespace {

namespace fs = std::filesystem;
using namespace vkface::synth;

struct BenchSynthOptions {
    std::uint64_t frames = 300; // mouth frames per run (eye frames: twice as many)
    int runs = 3;
    std::string folder;
};

Moment sweep(double t) {
    Moment m;
    const double cycle = 0.8; // seconds per shape
    const auto shape = static_cast<std::size_t>(t / cycle) % rig::kShapeCount;
    m.weights[shape] = static_cast<float>(std::sin(M_PI * std::fmod(t, cycle) / cycle));
    m.weights[*rig::indexOf("eyeBlinkLeft")] = std::fmod(t, 3.0) < 0.15 ? 1.0f : 0.0f;
    m.neutral = m.weights[shape] < 0.05f ? 1.0f : 0.0f;
    m.head = glm::angleAxis(static_cast<float>(0.1 * std::sin(t)), glm::normalize(glm::vec3(0.3f, 1.0f, 0.1f)));
    return m;
}

// This process's CPU time (user and system, all threads: lavapipe's included), seconds.
double cpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const auto seconds = [](const timeval& t) {
        return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

struct Rates {
    double wall = 0; // frames per second
    double cpu = 0;  // frames per CPU second: what the machine's load does not change much
};

Result<Rates> run(DeviceContext& device, const fs::path& folder, bool mouth, bool eye, std::uint64_t frames) {
    DatasetOptions options;
    options.mouth = mouth;
    options.eye = eye;
    options.force = true;
    options.description = {{"command", "vkface bench-synth"}};
    Identity identity;
    identity.seed = 1; // the first training seed
    identity.appearance = renderer::Appearance::random(identity.seed);
    SessionConditions conditions;
    conditions.slippage = renderer::Slippage::random(1);
    conditions.slippageDrift = renderer::Slippage::random(2, 0.5f);
    conditions.lighting = {0.7f, 1.0f};
    conditions.noise = 0.02f;
    Take take;
    take.identitySeed = identity.seed;
    take.duration = static_cast<double>(frames) / kMouthFps;
    take.at = sweep;
    const auto start = std::chrono::steady_clock::now();
    const double cpuStart = cpuSeconds();
    VKFACE_ASSIGN(std::unique_ptr<DatasetWriter> writer, DatasetWriter::create(folder, options));
    VKFACE_ASSIGN(std::unique_ptr<SyntheticHeadset> headset,
                  SyntheticHeadset::create(device, identity, conditions, storedHeadsetOptions(0)));
    VKFACE_TRY(writeTake(*writer, *headset, take));
    VKFACE_TRY(writer->finish());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = cpuSeconds() - cpuStart;
    // Checked: the dataset opens, has every frame, and its first and last frames decode.
    VKFACE_ASSIGN(const Dataset d, Dataset::open(folder));
    std::uint64_t total = 0;
    for (Camera c : {Camera::Mouth, Camera::Eye}) {
        if (!d.has(c)) {
            continue;
        }
        if (d.frames(c) != framesOver(c, take.duration)) {
            return makeError(fmt::format("the {} camera wrote {} frames, not {}", cameraName(c), d.frames(c),
                                         framesOver(c, take.duration)));
        }
        VKFACE_TRY(d.image(c, 0));
        VKFACE_TRY(d.image(c, d.frames(c) - 1));
        total += d.frames(c);
    }
    return Rates{static_cast<double>(total) / seconds, static_cast<double>(total) / cpu};
}

std::uint64_t folderBytes(const fs::path& folder, const char* camera) {
    std::uint64_t bytes = 0;
    for (const auto& entry : fs::directory_iterator(folder / camera)) {
        if (entry.path().extension() == ".png") {
            bytes += entry.file_size();
        }
    }
    return bytes;
}

Result<void> benchSynth(const BenchSynthOptions& o, const GlobalOptions& global) {
    if (o.frames < 10 || o.runs < 1) {
        return makeError("--frames must be at least 10 and --runs at least 1");
    }
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    const fs::path folder = o.folder.empty()
                                ? fs::temp_directory_path() / fmt::format("vkface-bench-synth-{}", ::getpid())
                                : fs::path(o.folder);
    fmt::print("device: {}\nwriting {} mouth frames (30 fps) and/or {} eye frames (60 fps) per run, {} runs, into {}\n",
               device->describe(), o.frames, 2 * o.frames, o.runs, folder.string());
    struct Case {
        const char* name;
        bool mouth, eye;
        std::vector<double> rates, cpuRates;
        std::uint64_t pngBytes = 0;
    };
    std::vector<Case> cases = {
        {"mouth", true, false, {}, {}}, {"eye", false, true, {}, {}}, {"mouth+eye", true, true, {}, {}}};
    // Alternated run by run, so a change in the machine's load falls on every case alike.
    for (int r = 0; r < o.runs; ++r) {
        for (Case& c : cases) {
            VKFACE_ASSIGN(const Rates rate, run(*device, folder, c.mouth, c.eye, o.frames));
            c.rates.push_back(rate.wall);
            c.cpuRates.push_back(rate.cpu);
            c.pngBytes = (c.mouth ? folderBytes(folder, "mouth") : 0) + (c.eye ? folderBytes(folder, "eye") : 0);
        }
    }
    std::error_code ec;
    fs::remove_all(folder, ec);
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) > 0) {
        fmt::print("load average (1 min) at the end: {:.1f}\n", load[0]);
    }
    fmt::print("{:<10} {:>16} {:>10} {:>10} {:>20} {:>14}\n", "cameras", "frames/s median", "min", "max",
               "frames/CPU-s median", "KB per frame");
    for (Case& c : cases) {
        std::sort(c.rates.begin(), c.rates.end());
        std::sort(c.cpuRates.begin(), c.cpuRates.end());
        const std::uint64_t frames = (c.mouth ? o.frames : 0) + (c.eye ? 2 * o.frames : 0);
        fmt::print("{:<10} {:>16.1f} {:>10.1f} {:>10.1f} {:>20.1f} {:>14.2f}\n", c.name, c.rates[c.rates.size() / 2],
                   c.rates.front(), c.rates.back(), c.cpuRates[c.cpuRates.size() / 2],
                   static_cast<double>(c.pngBytes) / 1024.0 / double(frames));
    }
    return {};
}

void setupBenchSynth(CLI::App& cmd, GlobalOptions& global) {
    static BenchSynthOptions o;
    cmd.description("Time writing synthetic datasets: frames per second of each camera at the stored size");
    cmd.add_option("--frames", o.frames, "Mouth frames per run (eye: twice as many)")->capture_default_str();
    cmd.add_option("--runs", o.runs, "Runs per case (the median is printed)")->capture_default_str();
    cmd.add_option("--folder", o.folder, "Where to write (default: a temporary folder, removed after)");
    cmd.callback([&global] {
        if (Result<void> r = benchSynth(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND_NAMED(benchSynth, "bench-synth", setupBenchSynth);

} // namespace vkface::tools
