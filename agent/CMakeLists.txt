# The learner, as four libraries whose includes run one way:
#   rl          -> Eigen, util        networks, Adam, noise, replay, DDPG/TD3
#   task        -> rl, sim            the tracking task, environments, episodes, fleets,
#                                     the load envelope and its draws
#   train       -> task               the sequential trainer, checkpoints, run directories
#   experiments -> train              evaluation, the paper suite, goals, sweeps
# and armtwin_agent, the umbrella the installed package offers as
# armtwin::agent. No DDS include anywhere in agent/.

armtwin_library(agent_rl
  rl/adam.cc
  rl/ddpg.cc
  rl/mlp.cc
  rl/noise.cc
  rl/replay_buffer.cc
)
target_link_libraries(armtwin_agent_rl PUBLIC Eigen3::Eigen armtwin_util armtwin_arch)

armtwin_library(agent_task
  task/action_map.cc
  task/envelope.cc
  task/environment.cc
  task/episode.cc
  task/fleet.cc
  task/tracking_task.cc
)
target_link_libraries(armtwin_agent_task PUBLIC armtwin_agent_rl armtwin_sim)

armtwin_library(agent_train
  train/checkpoint.cc
  train/run_directory.cc
  train/trainer.cc
  train/training_config.cc
  train/training_run.cc
)
target_link_libraries(armtwin_agent_train
  PUBLIC armtwin_agent_task
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)

armtwin_library(agent_experiments
  experiments/envelope_suite.cc
  experiments/evaluation.cc
  experiments/goals.cc
  experiments/suite.cc
  experiments/sweep.cc
  experiments/twin_pool.cc
)
target_link_libraries(armtwin_agent_experiments
  PUBLIC armtwin_agent_train nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)
# The paper suite reads its scenario files from here unless installed ones
# are found next to the executables (share/armtwin/scenarios).
target_compile_definitions(armtwin_agent_experiments PRIVATE
  ARMTWIN_SCENARIOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_library(armtwin_agent INTERFACE)
add_library(armtwin::agent ALIAS armtwin_agent)
set_target_properties(armtwin_agent PROPERTIES EXPORT_NAME agent)
target_link_libraries(armtwin_agent INTERFACE armtwin_agent_experiments)
