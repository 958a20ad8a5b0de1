#pragma once
// The run of a piconet of processes whose leadership moves, put together from
// its masters' periods (leader/succession_run.hpp): each master wrote the
// traces of every robot over its period, with the master column, and a
// summary.json whose "leadership" section says which steps it ran, how it
// ended and what it skipped, in a folder master_from_<k>/ of its own. The
// merge reads them all (anywhere under the run directory: a candidate's are
// in its own folder), checks that they follow each other step for step from
// step 0 to the end, and writes the run's trace_<robot>.csv (or .npy, when
// the periods were written with --trace-format binary) and summary.json
// with the function simulate() ends with (common/leadership/
// leadership_run.hpp: leadership_result()), so that a lockstep run's are
// leader --local's byte for byte. summary.json gains "network.periods": each
// period's folder, master, steps and network section.

#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/scenario.hpp"

namespace piconet::leader {

/// Merges the periods under `run_dir` into `run_dir`/trace_<robot>.csv (or
/// .npy: the periods' format) and summary.json (which it returns). Throws std::runtime_error naming
/// the file, the line and the field that is missing or does not fit.
nlohmann::json merge_leadership_run(const Scenario& scenario, const std::filesystem::path& run_dir);

}  // namespace piconet::leader
