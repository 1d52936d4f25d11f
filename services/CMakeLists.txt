# Thin executables around sim/ and agent/ on Fast DDS, and the two layers
# they share: armtwin_dds, generic (dds/), and armtwin_protocol, armtwin's
# topics over it (protocol/). Only agent_service links the agent library
# (through armtwin_dds_environment, the learner's environment over DDS).

# The QoS profiles ship next to the binaries: build/share/armtwin/.
configure_file(qos/armtwin_qos.xml ${CMAKE_BINARY_DIR}/share/armtwin/armtwin_qos.xml COPYONLY)

# The generic layer over Fast DDS: QoS profiles, the RAII participant,
# typed readers and writers, key filters, DDS Security from files, the
# transports. Nothing of armtwin's topics.
add_library(armtwin_dds
  dds/dds.cc
  dds/dds_security.cc
  dds/transport.cc
)
add_library(armtwin::dds ALIAS armtwin_dds)
target_include_directories(armtwin_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armtwin_dds
  PUBLIC armtwin_util fastrtps
  PRIVATE spdlog::spdlog armtwin_warnings)

# armtwin's protocol over it: the topics' traits, the participant with the
# twin-id filter and the roles, message conversion and checks, the lockstep
# client, DisturbancePublisher; and the processes' stop signals.
add_library(armtwin_protocol
  protocol/convert.cc
  protocol/disturbance_publisher.cc
  protocol/participant.cc
  protocol/security.cc
  protocol/twin_client.cc
  protocol/twin_filter.cc
  process.cc
)
add_library(armtwin::protocol ALIAS armtwin_protocol)
target_compile_definitions(armtwin_protocol PRIVATE
  ARMTWIN_QOS_SOURCE_FILE="${CMAKE_CURRENT_SOURCE_DIR}/qos/armtwin_qos.xml")
target_link_libraries(armtwin_protocol
  PUBLIC armtwin_dds armtwin_idl armtwin_sim
  PRIVATE spdlog::spdlog armtwin_warnings)

# The learner's environment over DDS.
add_library(armtwin_dds_environment protocol/dds_environment.cc)
target_link_libraries(armtwin_dds_environment
  PUBLIC armtwin_protocol armtwin_agent
  PRIVATE spdlog::spdlog armtwin_warnings)

# Every executable's command line, read one way (services/cli.h).
add_library(armtwin_cli STATIC cli.cc)
target_include_directories(armtwin_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armtwin_cli PUBLIC CLI11::CLI11 PRIVATE armtwin_warnings)

add_executable(arm_sim arm_sim/main.cc)
target_include_directories(arm_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(arm_sim PRIVATE armtwin_cli armtwin_sim CLI11::CLI11 armtwin_warnings)

add_executable(twin_service twin_service/main.cc twin_service/twin_server.cc)
target_link_libraries(twin_service PRIVATE armtwin_cli armtwin_protocol CLI11::CLI11 spdlog::spdlog armtwin_warnings)

add_executable(disturbance_service disturbance_service/main.cc)
target_link_libraries(disturbance_service PRIVATE armtwin_cli armtwin_protocol CLI11::CLI11 spdlog::spdlog armtwin_warnings)

# twinctl's subcommands, a library its main.cc wires.
add_library(armtwin_twinctl twinctl/twinctl.cc)
target_link_libraries(armtwin_twinctl
  PUBLIC armtwin_protocol CLI11::CLI11
  PRIVATE spdlog::spdlog armtwin_warnings)
add_executable(twinctl twinctl/main.cc)
target_link_libraries(twinctl PRIVATE armtwin_cli armtwin_twinctl spdlog::spdlog armtwin_warnings)

# twin_view's DDS side and its HTTP rules, a library of their own so that
# the fuzz target (fuzz/twin_view_request_fuzzer.cc) runs the code twin_view runs.
add_library(armtwin_twin_view STATIC twin_view/http_guard.cc twin_view/twin_view.cc)
target_include_directories(armtwin_twin_view PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armtwin_twin_view PUBLIC armtwin_protocol spdlog::spdlog nlohmann_json::nlohmann_json
  PkgConfig::HTTPLIB PRIVATE armtwin_warnings)
add_executable(twin_view twin_view/main.cc twin_view/http_server.cc)
target_compile_definitions(twin_view PRIVATE
  ARMTWIN_TWIN_VIEW_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/twin_view/web")
target_link_libraries(twin_view PRIVATE armtwin_cli armtwin_twin_view CLI11::CLI11 armtwin_warnings)
# The page, next to the executables (twin_view serves it from there).
configure_file(twin_view/web/index.html ${CMAKE_BINARY_DIR}/share/armtwin/twin_view/index.html COPYONLY)
configure_file(twin_view/web/app.js ${CMAKE_BINARY_DIR}/share/armtwin/twin_view/app.js COPYONLY)

add_executable(agent_service agent_service/main.cc agent_service/agent_wiring.cc)
target_link_libraries(agent_service PRIVATE armtwin_cli armtwin_dds_environment CLI11::CLI11 spdlog::spdlog armtwin_warnings)
