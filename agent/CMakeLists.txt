# armtwin_agent: MLP, Adam, replay buffer, exploration noise, DDPG/TD3,
# the tracking task (states, rewards (7)/(8)), the environment interface
# with its in-process implementation, sequential training, checkpoints,
# evaluation, the paper suite, its goals and seed sweeps.
# No DDS include; uses sim/ for trajectories and the in-process twin.
armtwin_library(agent
  adam.cc
  checkpoint.cc
  ddpg.cc
  environment.cc
  episode.cc
  evaluation.cc
  fleet.cc
  goals.cc
  mlp.cc
  noise.cc
  replay_buffer.cc
  run_directory.cc
  suite.cc
  sweep.cc
  tracking_task.cc
  trainer.cc
  training_config.cc
  training_run.cc
)
target_link_libraries(armtwin_agent
  PUBLIC Eigen3::Eigen armtwin_sim nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp Threads::Threads)
# The paper suite reads its scenario files from here unless installed ones
# are found next to the executables (share/armtwin/scenarios).
target_compile_definitions(armtwin_agent PRIVATE
  ARMTWIN_SCENARIOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/scenarios")
