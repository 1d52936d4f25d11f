# armtwin_agent: MLP, Adam, replay buffer, exploration noise, DDPG/TD3,
# the tracking task (states, rewards (7)/(8)), the environment interface
# with its in-process implementation, sequential training, checkpoints.
# No DDS include; uses sim/ for trajectories and the in-process twin.
add_library(armtwin_agent
  adam.cc
  checkpoint.cc
  ddpg.cc
  environment.cc
  episode.cc
  evaluation.cc
  mlp.cc
  noise.cc
  replay_buffer.cc
  run_directory.cc
  suite.cc
  tracking_task.cc
  trainer.cc
  training_config.cc
  training_run.cc
)
add_library(armtwin::agent ALIAS armtwin_agent)
set_target_properties(armtwin_agent PROPERTIES EXPORT_NAME agent)
target_include_directories(armtwin_agent PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${ARMTWIN_INSTALL_INCLUDEDIR}>)
target_link_libraries(armtwin_agent
  PUBLIC Eigen3::Eigen armtwin_sim
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json $<BUILD_INTERFACE:armtwin_warnings>)
# The paper suite reads its scenario files from here unless installed ones
# are found next to the executables (share/armtwin/scenarios).
target_compile_definitions(armtwin_agent PRIVATE
  ARMTWIN_SCENARIOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/scenarios")
