// espeak-ng speaking for the synthetic user, the same every time.
//
// espeak-ng's wave generator keeps state from one utterance to the next (pitch flutter, gain control and
// cycle counters live in function statics that nothing resets), so within one process the same sentence in
// the same voice comes out a few samples longer or shorter, with phoneme times a millisecond apart, depending
// on what was said before. A dataset must not depend on that. So each sentence is spoken through
// align::speak in a child process forked for it: every child starts from the parent's espeak-ng state,
// which stays as it was as long as the parent itself never synthesizes (nothing in synth/ does).
//
// The child only speaks, writes its result to a pipe and exits; the calling thread waits for it. Safe to
// call from any one thread at a time.
#pragma once

#include "align/speech_corpus.hpp"
#include "core/result.hpp"

#include <string_view>

namespace vkface::synth {

Result<align::SpokenSentence> speakFresh(std::string_view text, const align::Voice& voice);

} // namespace vkface::synth
