#pragma once

/// @file
/// The one parallel-for of the experiments: jobs spread over twins, a
/// thread per twin taking the next job in order until none is left.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "agent/task/environment.h"

namespace armtwin::agent {

/// Asks each provider for the environment of (model, config) and requires
/// that it holds no disturbance: an experiment whose jobs each set their
/// own. @throws what AwaitHeldDisturbances throws, naming `experiment`.
void RequireCalmTwins(const std::vector<EnvironmentProvider*>& twins, const sim::ArmModel& model,
                      const sim::TwinConfig& config, const std::string& experiment);

/// The twins that ran an experiment, each described once, in order ("; "
/// between; empty descriptions skipped): in-process twins all describe
/// themselves alike.
std::string DescribeTwins(const std::vector<std::string>& environments);

/// Runs `run(job, twin)` for every job 0 … jobs − 1, on `twins` threads
/// (one twin each; with one twin, in this thread, in order). `done(job)` is
/// called after each, from one thread at a time, in the order the jobs end.
/// The first exception stops every thread after its current job and is
/// rethrown here.
void ForEachOnTwins(std::size_t jobs, std::size_t twins, const std::function<void(std::size_t, std::size_t)>& run,
                    const std::function<void(std::size_t)>& done = nullptr);

}  // namespace armtwin::agent
