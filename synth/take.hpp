// A performance as the dataset writer and the session writer sample it (dataset.hpp Take), with what made
// it (identity, conditions, script segments) for the dataset's description.
#pragma once

#include "synth/dataset.hpp"
#include "synth/performance.hpp"

namespace vkface::synth {

// The take samples `performance`, which must outlive it.
Take takeOf(const Performance& performance, const SessionConditions& conditions, std::uint32_t session);

nlohmann::json describe(const Identity& identity);
nlohmann::json describe(const SessionConditions& conditions);

} // namespace vkface::synth
