# armtwin_sim: the arm's parameters, analytic model, ODE twin, reference
# trajectories, disturbance profiles and CSV I/O. No DDS include.
armtwin_library(sim
  analytic_twin.cc
  arm_dynamics.cc
  arm_kinematics.cc
  arm_model.cc
  controllers.cc
  csv.cc
  disturbance.cc
  id.cc
  ode_twin.cc
  replay.cc
  scenario.cc
  trajectory.cc
  twin.cc
  twin_session.cc
)
target_link_libraries(armtwin_sim
  PUBLIC Eigen3::Eigen yaml-cpp armtwin_util armtwin_arch
  PRIVATE PkgConfig::ODE)
# ODE's headers are needed by code that reaches into the twin's world (the
# benchmark), so expose them to whoever asks for armtwin::sim_ode.
add_library(armtwin_sim_ode INTERFACE)
add_library(armtwin::sim_ode ALIAS armtwin_sim_ode)
target_link_libraries(armtwin_sim_ode INTERFACE armtwin_sim PkgConfig::ODE)
