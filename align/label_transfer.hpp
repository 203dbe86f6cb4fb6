// Label transfer as files: one subject recording labelled from the reference's (read the audio and the
// reference labels, align, transfer, write the subject's CSV and optionally a PNG), and the plan of a batch
// over a folder of subjects × sentences laid out as
//     <reference dir>/<sentence>.wav  and  <reference dir>/<sentence>.csv   (the artist-labelled reference)
//     <subjects dir>/<subject>/<sentence>.wav                              (every other subject)
//     → <out dir>/<subject>/<sentence>.csv  (and <sentence>.png with plots)
// Audio may be any format libsndfile reads (.wav, .flac, .ogg, .aiff, ...).
#pragma once

#include "align/aligner.hpp"
#include "align/labels.hpp"
#include "align/plot.hpp"
#include "core/result.hpp"

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::align {

struct TransferJob {
    std::string subject;  // for reports: the subject folder's name (empty for a single pair)
    std::string sentence; // the audio file's stem
    std::filesystem::path referenceAudio;
    std::filesystem::path referenceLabels;
    std::filesystem::path subjectAudio;
    std::filesystem::path outLabels;
    std::filesystem::path plot; // empty: no plot
};

struct TransferSettings {
    AlignOptions align;
    TransferOptions transfer;
    PlotOptions plot;
    // Called as each stage of a job starts ("reading the audio and labels", "aligning the audio", ...), for
    // a progress line; may be empty.
    std::function<void(std::string_view stage)> onStage;
};

struct TransferReport {
    double referenceSpeechSeconds = 0;
    double subjectSpeechSeconds = 0;
    double meanPathCost = 0;
    SearchMethod method = SearchMethod::Full;
    std::size_t cells = 0;
    std::size_t peakBytes = 0;
    std::size_t frames = 0; // subject label rows written
    double seconds = 0;     // wall time of the whole job
    // Where the time went: reading the inputs, the alignment's own stages, carrying the labels, writing.
    double readSeconds = 0, transferSeconds = 0, writeSeconds = 0;
    StageSeconds align;
};

// Creates the output folder if needed; a failure leaves no partial output file. `aligner`, when given,
// aligns with its own options instead of settings.align (a batch keeps one, and with it its buffers);
// a plot needs those options to keep a preview (AlignOptions::previewSize).
Result<TransferReport> runTransfer(const TransferJob& job, const TransferSettings& settings,
                                   Aligner* aligner = nullptr);

// The preview size runTransfer asks for when a job has a plot.
constexpr std::size_t kPlotPreviewSize = 400;

struct BatchPlan {
    std::vector<TransferJob> jobs;
    std::vector<std::string> skipped; // "<subject>/<file>: why", e.g. no reference for that sentence
};

// Errors when a folder is missing or holds no reference sentence with its labels, or no subject folder.
Result<BatchPlan> planBatch(const std::filesystem::path& referenceDir, const std::filesystem::path& subjectsDir,
                            const std::filesystem::path& outDir, bool plots);

bool isAudioFile(const std::filesystem::path& path);

} // namespace vkface::align
