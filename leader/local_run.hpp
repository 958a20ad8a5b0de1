#pragma once
// `leader --local`: the whole formation in this process (common/simulate),
// then the run directory (traces, summary.json) and the error table.

#include <filesystem>
#include <ostream>

#include "common/scenario.hpp"
#include "common/simulate.hpp"

namespace piconet::leader {

/// What a local run writes into its directory.
enum class LocalOutput {
  kTraces,       ///< trace_<robot>.csv per robot and summary.json
  kSummaryOnly,  ///< summary.json alone (the same bytes as with traces)
};

/// Simulates `scenario`, writes `out_dir` and prints the error table to
/// `table`, and returns the run (for the live view's replay). Throws
/// std::runtime_error when the directory cannot be written.
SimulationResult run_local(const Scenario& scenario, const std::filesystem::path& out_dir,
                           std::ostream& table, LocalOutput output = LocalOutput::kTraces,
                           TraceFormat format = TraceFormat::kCsv);

}  // namespace piconet::leader
