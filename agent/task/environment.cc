#include "agent/task/environment.h"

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

std::vector<HeldLoad> InProcessEnvironment::LoadsHeld(bool) {
  std::vector<HeldLoad> loads;
  for (const sim::TwinSession::HeldDisturbance& h : session_.HeldNow()) loads.push_back({h.id, h.profile, ""});
  return loads;
}

void InProcessEnvironment::AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) {
  const std::size_t held = session_.held_disturbances();
  if (at_least ? held >= count : held == count) return;
  throw std::runtime_error(why + ": the twin holds " + std::to_string(held) + " disturbance(s), expected " +
                           (at_least ? "at least " : "") + std::to_string(count));
}

InProcessProvider::InProcessProvider(std::size_t envs) : envs_(envs) {
  if (envs < 1) throw std::invalid_argument("--envs must be at least 1");
}

Environment& InProcessProvider::Get(const sim::ArmModel& model, const sim::TwinConfig& config) {
  fleet_.clear();
  fleet_.push_back(std::make_unique<InProcessEnvironment>(model, config));
  return *fleet_.front();
}

std::vector<Environment*> InProcessProvider::GetFleet(const sim::ArmModel& model, const sim::TwinConfig& config) {
  fleet_.clear();
  std::vector<Environment*> envs;
  for (std::size_t k = 0; k < envs_; ++k) {
    fleet_.push_back(std::make_unique<InProcessEnvironment>(model, config));
    envs.push_back(fleet_.back().get());
  }
  return envs;
}

}  // namespace armtwin::agent
