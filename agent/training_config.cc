#include "agent/training_config.h"

#include <stdexcept>

#include "sim/yaml_fields.h"

namespace armtwin::agent {
namespace {

using sim::YamlSection;

void ReadDdpg(const YAML::Node& node, const std::string& path, DdpgConfig* c) {
  YamlSection s(node, path);
  s.Read("hidden", &c->hidden);
  s.Read("gamma", &c->gamma);
  s.Read("actor_lr", &c->actor_lr);
  s.Read("critic_lr", &c->critic_lr);
  s.Read("rho", &c->rho);
  s.Read("batch_size", &c->batch_size);
  s.Read("buffer_size", &c->buffer_size);
  s.Read("warmup_steps", &c->warmup_steps);
  s.Read("updates_per_step", &c->updates_per_step);
  s.Read("grad_clip", &c->grad_clip);
  s.Read("noise", &c->noise);
  s.Read("noise_sigma", &c->noise_sigma);
  s.Read("ou_theta", &c->ou_theta);
  s.Read("td3", &c->td3);
  s.Read("policy_delay", &c->policy_delay);
  s.Read("target_noise", &c->target_noise);
  s.Read("target_noise_clip", &c->target_noise_clip);
  s.Read("n_step", &c->n_step);
  s.Read("random_steps", &c->random_steps);
  s.Read("reward_scale", &c->reward_scale);
  s.RejectUnknownKeys();
}

void ReadStage(const YAML::Node& node, const std::string& path, StageConfig* c) {
  YamlSection s(node, path);
  s.Read("trajectory", &c->trajectory);
  s.Read("threshold", &c->threshold);
  s.Read("max_episodes", &c->max_episodes);
  s.Read("points", &c->points);
  s.Read("evaluate_every", &c->evaluate_every);
  s.Read("evaluate_undisturbed", &c->evaluate_undisturbed);
  s.RejectUnknownKeys();
}

void ReadTask(const YAML::Node& node, TrainingConfig* c) {
  YamlSection task(node, "task");
  task.Read("action_scale", &c->action_scale);
  task.Read("action_linear_fraction", &c->action_linear_fraction);
  task.Read("termination_error", &c->termination_error);
  task.Allow("reward");
  task.Allow("observation");
  task.RejectUnknownKeys();
  if (!node) return;
  YamlSection reward(node["reward"], "task.reward");
  RewardConfig& r = c->task.reward;
  reward.Read("a", &r.a);
  reward.Read("b", &r.b);
  reward.Read("c", &r.c);
  reward.Read("d", &r.d);
  reward.Read("f", &r.f);
  reward.Read("h", &r.h);
  reward.Read("alpha", &r.alpha);
  reward.Read("beta", &r.beta);
  reward.RejectUnknownKeys();
  YamlSection obs(node["observation"], "task.observation");
  ObservationConfig& o = c->task.observation;
  obs.Read("error_scale", &o.error_scale);
  obs.Read("rate_scale", &o.rate_scale);
  obs.Read("integral_scale", &o.integral_scale);
  obs.Read("integral_limit", &o.integral_limit);
  obs.Read("clip", &o.clip);
  obs.Read("transform", &o.transform);
  obs.Read("desired_pair2", &o.desired_pair2);
  obs.Read("load", &o.load);
  obs.Read("torque_scale", &o.torque_scale);
  obs.Read("acceleration_scale", &o.acceleration_scale);
  obs.Read("desired", &o.desired);
  obs.RejectUnknownKeys();
}

}  // namespace

TrainingConfig ParseTrainingConfig(const std::string& yaml_text) {
  const YAML::Node doc = sim::ParseYamlDocument(yaml_text, "training config");
  if (!doc || !doc.IsMap()) throw std::invalid_argument("training config: expected a mapping at the top level");
  TrainingConfig c;
  YamlSection top(doc, "config");
  int seed = static_cast<int>(c.seed);
  top.Read("seed", &seed);
  if (seed < 0) throw std::invalid_argument("seed: must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  top.Read("mode", &c.mode);
  top.Read("checkpoint_every", &c.checkpoint_every);
  for (const char* section : {"task", "pair1", "pair2", "stage1", "stage2", "arm", "twin"}) top.Allow(section);
  top.RejectUnknownKeys();
  ReadTask(doc["task"], &c);
  ReadDdpg(doc["pair1"], "pair1", &c.pair1);
  ReadDdpg(doc["pair2"], "pair2", &c.pair2);
  ReadStage(doc["stage1"], "stage1", &c.stage1);
  ReadStage(doc["stage2"], "stage2", &c.stage2);
  Validate(c);
  return c;
}

TrainingConfig LoadTrainingConfig(const std::string& path) {
  try {
    return ParseTrainingConfig(sim::ReadTextFile(path));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

std::string WithSeed(const std::string& yaml_text, std::uint64_t seed) {
  YAML::Node doc = YAML::Load(yaml_text);
  if (!doc.IsMap() && !doc.IsNull()) throw std::invalid_argument("a training config must be a YAML mapping");
  doc["seed"] = seed;
  YAML::Emitter out;
  out << doc;
  return std::string(out.c_str()) + "\n";
}

std::string WithValue(const std::string& yaml_text, const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("'" + assignment + "': expected KEY=VALUE (e.g. stage1.max_episodes=50)");
  }
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("'" + assignment + "': the value is not YAML: " + e.msg);
  }
  YAML::Node doc = YAML::Load(yaml_text);
  if (!doc.IsMap() && !doc.IsNull()) throw std::invalid_argument("a training config must be a YAML mapping");
  // Walk (and make) the mappings down to the last key. yaml-cpp's operator[]
  // on a node returns a handle into the same document.
  std::vector<YAML::Node> path = {doc};
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (part.empty()) throw std::invalid_argument("'" + assignment + "': empty key part in '" + key + "'");
    YAML::Node& parent = path.back();
    if (dot == std::string::npos) {
      parent[part] = value;
      break;
    }
    if (!parent[part].IsDefined() || parent[part].IsNull()) parent[part] = YAML::Node(YAML::NodeType::Map);
    if (!parent[part].IsMap()) {
      throw std::invalid_argument("'" + assignment + "': '" + key.substr(0, dot) + "' is not a mapping");
    }
    path.push_back(parent[part]);
    begin = dot + 1;
  }
  YAML::Emitter out;
  out << doc;
  return std::string(out.c_str()) + "\n";
}

}  // namespace armtwin::agent
