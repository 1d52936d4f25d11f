# Thin executables around sim/ and agent/ on Fast DDS, and armtwin_dds,
# the small layer they share: QoS profiles, RAII participant, typed
# readers/writers, message conversions, the lockstep client. Only
# agent_service links the agent library (through armtwin_dds_environment,
# the learner's environment over DDS).

# The QoS profiles ship next to the binaries: build/share/armtwin/.
configure_file(qos/armtwin_qos.xml ${CMAKE_BINARY_DIR}/share/armtwin/armtwin_qos.xml COPYONLY)

add_library(armtwin_dds
  dds/convert.cc
  dds/dds.cc
  dds/disturbance_publisher.cc
  dds/security.cc
  dds/transport.cc
  dds/twin_client.cc
  dds/twin_filter.cc
  process.cc
)
add_library(armtwin::dds ALIAS armtwin_dds)
target_include_directories(armtwin_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(armtwin_dds PRIVATE
  ARMTWIN_QOS_SOURCE_FILE="${CMAKE_CURRENT_SOURCE_DIR}/qos/armtwin_qos.xml")
target_link_libraries(armtwin_dds
  PUBLIC armtwin_idl armtwin_sim fastrtps
  PRIVATE spdlog::spdlog armtwin_warnings)

add_library(armtwin_dds_environment dds/agent_wiring.cc dds/dds_environment.cc)
target_link_libraries(armtwin_dds_environment
  PUBLIC armtwin_dds armtwin_agent CLI11::CLI11
  PRIVATE spdlog::spdlog armtwin_warnings)

add_executable(arm_sim arm_sim/main.cc)
target_include_directories(arm_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(arm_sim PRIVATE armtwin_sim CLI11::CLI11 armtwin_warnings)

add_executable(twin_service twin_service/main.cc twin_service/twin_server.cc)
target_link_libraries(twin_service PRIVATE armtwin_dds CLI11::CLI11 spdlog::spdlog armtwin_warnings)

add_executable(disturbance_service disturbance_service/main.cc)
target_link_libraries(disturbance_service PRIVATE armtwin_dds CLI11::CLI11 spdlog::spdlog armtwin_warnings)

# twinctl's subcommands, a library its main.cc wires.
add_library(armtwin_twinctl twinctl/twinctl.cc)
target_link_libraries(armtwin_twinctl
  PUBLIC armtwin_dds CLI11::CLI11
  PRIVATE spdlog::spdlog armtwin_warnings)
add_executable(twinctl twinctl/main.cc)
target_link_libraries(twinctl PRIVATE armtwin_twinctl spdlog::spdlog armtwin_warnings)

add_executable(twin_view twin_view/main.cc twin_view/http_server.cc twin_view/twin_view.cc)
target_compile_definitions(twin_view PRIVATE
  ARMTWIN_TWIN_VIEW_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/twin_view/web")
target_link_libraries(twin_view PRIVATE armtwin_dds CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json
  PkgConfig::HTTPLIB armtwin_warnings)
# The page, next to the executables (twin_view serves it from there).
configure_file(twin_view/web/index.html ${CMAKE_BINARY_DIR}/share/armtwin/twin_view/index.html COPYONLY)
configure_file(twin_view/web/app.js ${CMAKE_BINARY_DIR}/share/armtwin/twin_view/app.js COPYONLY)

add_executable(agent_service agent_service/main.cc)
target_link_libraries(agent_service PRIVATE armtwin_dds_environment CLI11::CLI11 spdlog::spdlog armtwin_warnings)
