#include "agent/environment.h"

#include <stdexcept>

namespace armtwin::agent {

InProcessEnvironment::InProcessEnvironment(const sim::ArmModel& model, const sim::TwinConfig& config,
                                           const std::vector<sim::NamedDisturbance>& disturbances)
    : session_(model, config) {
  session_.HoldScenario(disturbances);
}

void InProcessEnvironment::ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& scenario) {
  for (const sim::NamedDisturbance& d : scenario) session_.Cancel(d.id);
}

void InProcessEnvironment::AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) {
  const std::size_t held = session_.held_disturbances();
  if (at_least ? held >= count : held == count) return;
  throw std::runtime_error(why + ": the twin holds " + std::to_string(held) + " disturbance(s), expected " +
                           (at_least ? "at least " : "") + std::to_string(count));
}

}  // namespace armtwin::agent
