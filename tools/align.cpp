// vkface align: label transfer by audio alignment (align/). One pair:
//   vkface align --reference ref.wav --reference-labels ref.csv --subject subj.wav --fps 30 --out subj.csv
// or a batch over folders of subjects × sentences (layout in align/label_transfer.hpp):
//   vkface align --reference-dir ref/ --subjects-dir subjects/ --out-dir labels/ [--plots]
#include "align/label_transfer.hpp"
#include "tools/commands.hpp"
#include "tools/lib/progress.hpp"
#include "tools/options.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>

namespace vkface::tools {

namespace {

struct AlignArguments {
    std::string reference, referenceLabels, subject, out, plot;
    std::string referenceDir, subjectsDir, outDir;
    bool plots = false;
    bool keepMean = false;
    double windowMs = 25, hopMs = 10, bandMs = 0;
    align::TransferSettings settings;
};

void addOptions(CLI::App& cmd, AlignArguments& a) {
    cmd.add_option("--reference", a.reference, "Reference utterance audio (WAV, FLAC, ...)");
    cmd.add_option("--reference-labels", a.referenceLabels, "Reference labels CSV (frame,time,<shapes>,neutral)");
    cmd.add_option("--subject", a.subject, "Subject utterance audio, the same sentence");
    cmd.add_option("-o,--out", a.out, "Subject labels CSV to write")->check(outputPath());
    cmd.add_option("--plot", a.plot, "PNG to write: cost matrix with the path, and transferred curves")
        ->check(outputPath());
    cmd.add_option("--reference-dir", a.referenceDir, "Batch: folder of <sentence>.wav + <sentence>.csv");
    cmd.add_option("--subjects-dir", a.subjectsDir, "Batch: folder of <subject>/<sentence>.wav");
    cmd.add_option("--out-dir", a.outDir, "Batch: labels are written to <out-dir>/<subject>/<sentence>.csv")
        ->check(outputPath());
    cmd.add_flag("--plots", a.plots, "Batch: write a PNG beside every CSV");

    align::TransferOptions& t = a.settings.transfer;
    cmd.add_option("--fps", t.fps, "Subject video frame rate")->capture_default_str()->check(finiteIn(1, 1000));
    cmd.add_option("--frames", t.frames, "Subject video frames (default: every frame time within its audio)")
        ->check(countIn(1, 100'000'000));
    cmd.add_option("--reference-fps", t.referenceFps, "Reference labels frame rate (default: from their times)")
        ->check(finiteIn(1, 1000));
    cmd.add_option("--frame-tolerance", t.frameTolerance, "Frames by which labels and audio lengths may disagree")
        ->capture_default_str()
        ->check(finiteIn(0, 1000));

    align::AlignOptions& o = a.settings.align;
    cmd.add_option("--window-ms", a.windowMs, "STFT window")->capture_default_str()->check(finiteIn(1, 1000));
    cmd.add_option("--hop-ms", a.hopMs, "STFT hop")->capture_default_str()->check(finiteIn(0.1, 1000));
    cmd.add_option("--fft-size", o.stft.fftSize, "FFT size (default: the power of two at or above the window)")
        ->check(countIn(16, 65536));
    cmd.add_option("--max-frequency", o.stft.maxFrequency, "Highest STFT bin kept, Hz")
        ->capture_default_str()
        ->check(finiteIn(100, 96000));
    cmd.add_option("--analysis-rate", o.analysisRate, "Rate both inputs are analysed at (default: the reference's)")
        ->check(finiteIn(1000, 192000));
    cmd.add_option("--compression", o.compression, "Log compression log(1 + c·x) of magnitudes; 0: linear")
        ->capture_default_str()
        ->check(finiteIn(0, 1e6));
    cmd.add_flag("--no-mean-subtraction", a.keepMean,
                 "Keep each bin's mean over the speech (the paper's plain magnitudes; less robust across voices)");
    cmd.add_option("--silence-db", o.silenceDb, "Leading/trailing frames this far below the peak are silence")
        ->capture_default_str()
        ->check(finiteIn(1, 200));
    cmd.add_option("--min-peak-db", o.minPeakDbfs, "Audio whose loudest frame is below this (dBFS) is silent")
        ->capture_default_str()
        ->check(finiteIn(-200, 0));
    cmd.add_option("--max-warp", o.maxWarp, "Largest ratio of speech durations accepted")
        ->capture_default_str()
        ->check(finiteIn(1, 100));
    cmd.add_option("--band-ms", a.bandMs, "Sakoe-Chiba band half-width (0: none)")
        ->capture_default_str()
        ->check(finiteIn(0, 1e7));
    cmd.add_option("--diagonal-weight", o.dtw.diagonalWeight, "DTW diagonal step weight (1: symmetric1, 2: symmetric2)")
        ->capture_default_str()
        ->check(finiteIn(0.5, 4));
    cmd.add_option("--max-cells", o.dtw.maxCells, "Larger cost matrices use the multiscale search")
        ->capture_default_str()
        ->check(countIn(1000, 4'000'000'000));
}

std::string megabytes(std::size_t bytes) {
    return fmt::format("{:.1f} MiB", static_cast<double>(bytes) / 1048576.0);
}

// --verbose: where one job's time went.
void printStages(const align::TransferReport& r) {
    fmt::print(stderr,
               "stages: reading {:.0f} ms, resampling {:.0f} ms, spectrograms {:.0f} ms, DTW {:.0f} ms, carrying the "
               "labels {:.0f} ms, writing {:.0f} ms\n",
               r.readSeconds * 1000, r.align.resample * 1000, r.align.stft * 1000, r.align.dtw * 1000,
               r.transferSeconds * 1000, r.writeSeconds * 1000);
}

void runSingle(AlignArguments& a, bool verbose) {
    if (a.reference.empty() || a.referenceLabels.empty() || a.subject.empty() || a.out.empty()) {
        fail("give --reference, --reference-labels, --subject and --out (or the batch options --reference-dir, "
             "--subjects-dir and --out-dir)");
        return;
    }
    align::TransferJob job{"", "", a.reference, a.referenceLabels, a.subject, a.out, a.plot};
    // One long file: the stage it is in and the time so far (a count would mean nothing).
    Progress progress("aligning", 0, "");
    align::TransferSettings settings = a.settings;
    settings.onStage = [&progress](std::string_view stage) { progress.stage(stage); };
    Result<align::TransferReport> report = align::runTransfer(job, settings);
    progress.finish();
    if (!report) {
        fail(report.error().message);
        return;
    }
    const align::TransferReport& r = report.value();
    fmt::print("speech: reference {:.2f} s, subject {:.2f} s (ratio {:.2f})\n", r.referenceSpeechSeconds,
               r.subjectSpeechSeconds, r.subjectSpeechSeconds / r.referenceSpeechSeconds);
    fmt::print("search: {}, {} cells, {} working memory; mean path cost {:.3f}\n", align::searchMethodName(r.method),
               r.cells, megabytes(r.peakBytes), r.meanPathCost);
    fmt::print("wrote {} frames at {:g} fps to {}{}{} ({:.0f} ms)\n", r.frames, a.settings.transfer.fps, a.out,
               a.plot.empty() ? "" : " and ", a.plot, r.seconds * 1000);
    if (verbose) {
        printStages(r);
    }
}

struct SubjectSummary {
    std::size_t aligned = 0, failed = 0;
    double cost = 0, minRatio = 1e9, maxRatio = 0, seconds = 0;
};

void runBatch(AlignArguments& a, bool verbose) {
    if (a.referenceDir.empty() || a.subjectsDir.empty() || a.outDir.empty()) {
        fail("a batch needs --reference-dir, --subjects-dir and --out-dir");
        return;
    }
    Result<align::BatchPlan> plan = align::planBatch(a.referenceDir, a.subjectsDir, a.outDir, a.plots);
    if (!plan) {
        fail(plan.error().message);
        return;
    }
    const std::vector<align::TransferJob>& jobs = plan.value().jobs;
    const bool terminal = isatty(fileno(stderr)) != 0;
    align::AlignOptions options = a.settings.align;
    if (a.plots && options.previewSize == 0) {
        options.previewSize = align::kPlotPreviewSize;
    }
    align::Aligner aligner(options); // one for the batch: its buffers are reused from pair to pair
    std::map<std::string, SubjectSummary> subjects;
    std::vector<std::string> failures;
    Progress progress("aligning", jobs.size(), "recordings");
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        const align::TransferJob& job = jobs[k];
        const std::string name = job.subject + "/" + job.sentence;
        progress.update(k, name);
        Result<align::TransferReport> report = align::runTransfer(job, a.settings, &aligner);
        SubjectSummary& s = subjects[job.subject];
        if (report) {
            const align::TransferReport& r = report.value();
            const double ratio = r.subjectSpeechSeconds / r.referenceSpeechSeconds;
            ++s.aligned;
            s.cost += r.meanPathCost;
            s.minRatio = std::min(s.minRatio, ratio);
            s.maxRatio = std::max(s.maxRatio, ratio);
            s.seconds += r.seconds;
            if (!terminal) {
                fmt::print("[{}/{}] {}: {} frames, pace {:.2f}, cost {:.3f}\n", k + 1, jobs.size(), name, r.frames,
                           ratio, r.meanPathCost);
            }
            if (verbose) {
                progress.finish();
                fmt::print(stderr, "{}: ", name);
                printStages(r);
            }
        } else {
            ++s.failed;
            failures.push_back(fmt::format("{}: {}", name, report.error().message));
            if (!terminal) {
                fmt::print("[{}/{}] {}: FAILED\n", k + 1, jobs.size(), name);
            }
        }
    }
    progress.finish();

    fmt::print("\n{:<20} {:>8} {:>7} {:>10} {:>14} {:>9}\n", "subject", "aligned", "failed", "mean cost",
               "pace min-max", "time");
    std::size_t aligned = 0;
    for (const auto& [name, s] : subjects) {
        aligned += s.aligned;
        fmt::print("{:<20} {:>8} {:>7} {:>10.3f} {:>6.2f}-{:<7.2f} {:>7.2f} s\n", name, s.aligned, s.failed,
                   s.aligned ? s.cost / static_cast<double>(s.aligned) : 0.0, s.aligned ? s.minRatio : 0.0, s.maxRatio,
                   s.seconds);
    }
    fmt::print("{} of {} recordings labelled into {}; {} failed, {} skipped\n", aligned, jobs.size(), a.outDir,
               failures.size(), plan.value().skipped.size());
    fmt::print("(pace: subject speech duration / reference speech duration; cost: mean cosine distance on the path)\n");
    for (const std::string& s : plan.value().skipped) {
        fmt::print("skipped {}\n", s);
    }
    for (const std::string& f : failures) {
        fmt::print(stderr, "failed {}\n", f);
    }
    if (!failures.empty() || jobs.empty()) {
        setExitCode(1);
    }
}

void setupAlign(CLI::App& cmd, GlobalOptions& global) {
    cmd.description("Transfer blendshape labels from a reference performance to another subject's by aligning their "
                    "audio (STFT, cosine distance, DTW)");
    auto args = std::make_shared<AlignArguments>();
    addOptions(cmd, *args);
    cmd.callback([args, &global] {
        AlignArguments& a = *args;
        a.settings.align.stft.windowSeconds = a.windowMs / 1000;
        a.settings.align.stft.hopSeconds = a.hopMs / 1000;
        a.settings.align.bandSeconds = a.bandMs / 1000;
        a.settings.align.subtractMean = !a.keepMean;
        const bool batch = !a.referenceDir.empty() || !a.subjectsDir.empty() || !a.outDir.empty();
        const bool single = !a.reference.empty() || !a.subject.empty() || !a.out.empty();
        if (batch && single) {
            fail("choose one pair (--reference, --subject, --out) or a batch (--reference-dir, --subjects-dir, "
                 "--out-dir), not both");
        } else if (batch) {
            runBatch(a, global.verbose);
        } else {
            runSingle(a, global.verbose);
        }
    });
}

} // namespace

VKFACE_COMMAND(align, setupAlign);

} // namespace vkface::tools
