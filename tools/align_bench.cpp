// vkface align-bench: the alignment benchmark. Speaks ~10 s of Harvard sentences with espeak-ng in one
// voice (the reference) and another (the subject), changes the subject's tempo segment by segment with
// sox, checks the alignment against the true time map, then times alignAudio on the decoded samples
// (resampling, STFT, features, DTW and the map; file reading excluded) and prints the medians.
#include "align/aligner.hpp"
#include "align/speech_corpus.hpp"
#include "tools/commands.hpp"
#include "tools/lib/shared_data.hpp"
#include "tools/options.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <unistd.h>

namespace vkface::tools {

namespace {

struct BenchArguments {
    double seconds = 10;
    int repeats = 21;
    std::string sentences = sharedData("data/harvard-sentences.txt").string();
    std::string referenceVoice = "en-us";
    std::string subjectVoice = "en-us+f3";
    double bandMs = 0;
    std::size_t maxCells = align::DtwOptions{}.maxCells;
};

// CPU time of this thread: on a shared machine, closer to the work done than wall time is.
double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

Result<std::string> textOfAtLeast(const std::vector<std::string>& lines, double seconds, const align::Voice& voice) {
    // espeak-ng says a Harvard sentence in about 2.2 s at 175 words per minute; add sentences until long enough.
    std::string text;
    for (std::size_t k = 0;; k = (k + 1) % lines.size()) {
        text += lines[k] + " ";
        if (text.size() > static_cast<std::size_t>(seconds * 14)) {
            VKFACE_ASSIGN(const align::SpokenSentence spoken, align::speak(text, voice));
            if (spoken.audio.duration() >= seconds) {
                return text;
            }
        }
    }
}

void runBench(const BenchArguments& args) {
    Result<std::vector<std::string>> lines = align::readLines(args.sentences);
    if (!lines || lines->empty()) {
        fail(lines ? args.sentences + " holds no sentences" : lines.error().message);
        return;
    }
    const align::Voice referenceVoice{args.referenceVoice, 175, 50};
    const align::Voice subjectVoice{args.subjectVoice, 175, 65};
    Result<std::string> text = textOfAtLeast(lines.value(), args.seconds, referenceVoice);
    if (!text) {
        fail(text.error().message);
        return;
    }
    Result<align::SpokenSentence> reference = align::speak(text.value(), referenceVoice);
    Result<align::SpokenSentence> subject = align::speak(text.value(), subjectVoice);
    if (!reference || !subject) {
        fail(reference ? subject.error().message : reference.error().message);
        return;
    }
    std::error_code error;
    const std::filesystem::path work =
        std::filesystem::temp_directory_path() / fmt::format("vkface-align-bench-{}", ::getpid());
    std::filesystem::create_directories(work, error);
    const double tempo[] = {1.1, 0.9, 1.05, 0.95};
    Result<align::TempoChange> warped = align::changeTempo(subject->audio, tempo, work);
    std::filesystem::remove_all(work, error);
    if (!warped) {
        fail(warped.error().message);
        return;
    }

    align::AlignOptions options;
    options.bandSeconds = args.bandMs / 1000;
    options.dtw.maxCells = args.maxCells;
    Result<align::Alignment> first = align::alignAudio(reference->audio, warped->audio, options);
    if (!first) {
        fail(first.error().message);
        return;
    }
    const align::ErrorStats e = align::mapError(
        first->subjectToReference, align::phonemeTruth(reference.value(), subject.value(), &warped->originalToWarped));
    fmt::print("pair: reference {} {:.2f} s, subject {} tempo 1.1/0.9/1.05/0.95 {:.2f} s, {} Hz\n", args.referenceVoice,
               reference->audio.duration(), args.subjectVoice, warped->audio.duration(), reference->audio.sampleRate);
    fmt::print("check: {} phoneme onsets, error median {:.1f} ms, p95 {:.1f} ms, max {:.1f} ms\n", e.count,
               e.median * 1e3, e.p95 * 1e3, e.max * 1e3);
    if (e.count == 0 || e.median > 0.020 || e.p95 > 0.050) {
        fail("the alignment misses the true time map (needs median ≤ 20 ms, p95 ≤ 50 ms); not timing it");
        return;
    }

    // One Aligner, as a batch uses: its buffers are allocated by the first run and reused after.
    align::Aligner aligner(options);
    std::vector<double> total, cpu, resample, stft, dtw;
    for (int k = 0; k < args.repeats; ++k) {
        const double cpuStart = threadCpuSeconds();
        const auto start = std::chrono::steady_clock::now();
        Result<align::Alignment> a = aligner.align(reference->audio, warped->audio);
        total.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        cpu.push_back(threadCpuSeconds() - cpuStart);
        VKFACE_CHECK(a.ok() && a->dtw.path.size() == first->dtw.path.size());
        resample.push_back(a->seconds.resample);
        stft.push_back(a->seconds.stft);
        dtw.push_back(a->seconds.dtw);
    }
    const align::Alignment& a = first.value();
    fmt::print("search: {}, {} x {} frames of {} bins, {} cells; memory: DTW search {:.2f} MiB (1 byte a cell, cost "
               "rows, GEMM block, coarser levels), everything held at once {:.2f} MiB\n",
               align::searchMethodName(a.dtw.method), a.referenceSpeech.frames, a.subjectSpeech.frames, a.featureDims,
               a.dtw.cells, static_cast<double>(a.dtw.peakBytes) / 1048576.0,
               static_cast<double>(a.peakBytes) / 1048576.0);
    fmt::print("align (one core, median of {}): {:.2f} ms wall, {:.2f} ms CPU  [resample {:.2f}, STFT + features "
               "{:.2f}, distances + DTW {:.2f}]; fastest {:.2f} ms\n",
               args.repeats, median(total) * 1e3, median(cpu) * 1e3, median(resample) * 1e3, median(stft) * 1e3,
               median(dtw) * 1e3, *std::min_element(total.begin(), total.end()) * 1e3);
}

void setupAlignBench(CLI::App& cmd, GlobalOptions&) {
    cmd.description("Benchmark audio alignment on a ~10 s pair of synthetic speech (checked against the true map)");
    auto args = std::make_shared<BenchArguments>();
    cmd.add_option("--seconds", args->seconds, "Length of the pair")->capture_default_str()->check(finiteIn(1, 3600));
    cmd.add_option("--repeats", args->repeats, "Timed runs")->capture_default_str()->check(countIn(1, 1000));
    cmd.add_option("--sentences", args->sentences, "Text, one sentence a line")->capture_default_str();
    cmd.add_option("--reference-voice", args->referenceVoice, "espeak-ng voice")->capture_default_str();
    cmd.add_option("--subject-voice", args->subjectVoice, "espeak-ng voice")->capture_default_str();
    cmd.add_option("--band-ms", args->bandMs, "Sakoe-Chiba band half-width (0: none)")
        ->capture_default_str()
        ->check(finiteIn(0, 1e7));
    cmd.add_option("--max-cells", args->maxCells, "Larger pairs use the multiscale search")
        ->capture_default_str()
        ->check(countIn(1000, 4'000'000'000));
    cmd.callback([args] { runBench(*args); });
}

VKFACE_COMMAND(align_bench, setupAlignBench);

} // namespace

} // namespace vkface::tools
