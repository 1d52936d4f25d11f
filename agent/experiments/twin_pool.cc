#include "agent/experiments/twin_pool.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace armtwin::agent {

void RequireCalmTwins(const std::vector<EnvironmentProvider*>& twins, const sim::ArmModel& model,
                      const sim::TwinConfig& config, const std::string& experiment) {
  for (EnvironmentProvider* twin : twins) {
    twin->Get(model, config)
        .AwaitHeldDisturbances(0, false,
                               experiment + " needs a twin without disturbances (twinctl cancel --all removes them)");
  }
}

std::string DescribeTwins(const std::vector<std::string>& environments) {
  std::string described;
  std::vector<std::string> named;
  for (const std::string& e : environments) {
    if (e.empty() || std::find(named.begin(), named.end(), e) != named.end()) continue;
    described += (described.empty() ? "" : "; ") + e;
    named.push_back(e);
  }
  return described;
}

void ForEachOnTwins(std::size_t jobs, std::size_t twins, const std::function<void(std::size_t, std::size_t)>& run,
                    const std::function<void(std::size_t)>& done) {
  if (twins == 0) throw std::invalid_argument("the experiment needs at least one twin");
  if (twins == 1) {
    for (std::size_t j = 0; j < jobs; ++j) {
      run(j, 0);
      if (done) done(j);
    }
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;
  std::vector<std::thread> workers;
  for (std::size_t t = 0; t < twins; ++t) {
    workers.emplace_back([&, t] {
      try {
        for (std::size_t j = next++; j < jobs && !failed.load(); j = next++) {
          run(j, t);
          const std::lock_guard<std::mutex> lock(mutex);
          if (done) done(j);
        }
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    });
  }
  for (std::thread& w : workers) w.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace armtwin::agent
