include(GoogleTest)

# Shared test helpers (CompareMatrices and friends).
add_library(armtwin_test_util INTERFACE)
target_include_directories(armtwin_test_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armtwin_test_util INTERFACE armtwin_sim GTest::gtest GTest::gtest_main)

# Every test has one label, its kind (ctest -L KIND; the test_labels test
# checks it):
#   unit       in-process GoogleTest tests, no DDS (and arm_sim as a process)
#   dds        tests that start DDS participants or service processes
#   scripts    the shell and Python script tests
#   browser    twin_view in headless Chromium
#   container  tests that run containers (none in ctest yet:
#              docker/test-in-container.sh runs after it)

# Under ASan (-DARMTWIN_SANITIZE=address,...), for `ctest` alone as for
# scripts/test-sanitized.sh: LeakSanitizer ignores the leaks a library
# forces (scripts/lsan.supp says which and why), set in ctest's own
# environment before any test runs, so the processes a test starts have it
# too; and the tests that run DDS skip ASan's new-delete-type-mismatch
# check, which Fast DDS 2.9.1 fails in its own code whenever a participant
# is deleted (a StatisticsWriterImpl deleted through a smaller type) and
# which ASan can only turn off as a whole.
set(armtwin_dds_sanitizer_env)
if(ARMTWIN_SANITIZE MATCHES "address")
  set(lsan_env ${CMAKE_CURRENT_BINARY_DIR}/lsan_env.cmake)
  file(WRITE ${lsan_env} "if(NOT \"\$ENV{LSAN_OPTIONS}\" MATCHES \"suppressions=\")\n"
       "  set(ENV{LSAN_OPTIONS} \"suppressions=${PROJECT_SOURCE_DIR}/scripts/lsan.supp:\$ENV{LSAN_OPTIONS}\")\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${lsan_env})
  set(armtwin_dds_sanitizer_env ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::new_delete_type_mismatch=0")
endif()

# armtwin_test(dir/name_test [LABEL kind] libs...): one GoogleTest executable
# from dir/name_test.cc, its tests labelled `kind`: by default dds for
# tests/services/, unit for the rest.
function(armtwin_test path)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "LABEL" "")
  get_filename_component(name ${path} NAME)
  if(NOT arg_LABEL)
    if(path MATCHES "^services/")
      set(arg_LABEL dds)
    else()
      set(arg_LABEL unit)
    endif()
  endif()
  set(sanitizer_env)
  if(arg_LABEL STREQUAL "dds")
    set(sanitizer_env ${armtwin_dds_sanitizer_env})
  endif()
  add_executable(${name} ${path}.cc)
  target_link_libraries(${name} PRIVATE armtwin_test_util armtwin_warnings ${arg_UNPARSED_ARGUMENTS})
  target_compile_definitions(${name} PRIVATE ARMTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "ARMTWIN_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" LABELS ${arg_LABEL}
               ${sanitizer_env})
endfunction()

armtwin_test(util/file_test)
armtwin_test(util/format_test)
armtwin_test(util/text_test armtwin_util)
armtwin_test(util/realtime_test armtwin_util)
armtwin_test(util/schema_test armtwin_agent_train CLI11::CLI11)
armtwin_test(sim/arm_model_test)
armtwin_test(sim/arm_kinematics_test)
armtwin_test(sim/arm_dynamics_test)
armtwin_test(sim/ode_twin_test PkgConfig::ODE)
armtwin_test(sim/analytic_twin_test)
armtwin_test(sim/trajectory_test)
armtwin_test(sim/disturbance_test)
armtwin_test(sim/csv_test)
armtwin_test(sim/replay_test)
armtwin_test(sim/twin_test)
armtwin_test(sim/twin_session_test)
armtwin_test(sim/scenario_test)
armtwin_test(sim/controllers_test PkgConfig::ODE)
armtwin_test(agent/rl/mlp_test armtwin_agent_rl)
armtwin_test(agent/rl/adam_test armtwin_agent_rl)
armtwin_test(agent/rl/replay_buffer_test armtwin_agent_rl)
armtwin_test(agent/rl/noise_test armtwin_agent_rl)
armtwin_test(agent/rl/ddpg_test armtwin_agent_rl)
armtwin_test(agent/task/action_map_test armtwin_agent_task)
armtwin_test(agent/task/tracking_task_test armtwin_agent_task)
armtwin_test(agent/task/episode_test armtwin_agent_task)
armtwin_test(agent/task/fleet_test armtwin_agent_experiments)
armtwin_test(agent/train/trainer_test armtwin_agent_train)
armtwin_test(agent/train/checkpoint_test armtwin_agent_train)
armtwin_test(agent/train/run_directory_test armtwin_agent_train)
armtwin_test(agent/experiments/suite_test armtwin_agent_experiments)
armtwin_test(agent/experiments/goals_test armtwin_agent_experiments)
armtwin_test(agent/experiments/sweep_test armtwin_agent_experiments)
armtwin_test(agent/experiments/result_schema_test armtwin_agent_experiments)
armtwin_test(agent/experiments/envelope_test armtwin_agent_experiments)
armtwin_test(agent/experiments/evaluation_test armtwin_agent_experiments)
# arm_sim as a process: no DDS.
armtwin_test(services/arm_sim_test LABEL unit)
# Every executable's command line (services/cli.h): parsed in-process, and
# each built tool's exit code for a mistake.
armtwin_test(services/cli_test LABEL unit armtwin_cli)
add_dependencies(cli_test arm_sim twin_service disturbance_service twinctl twin_view agent_service)
add_dependencies(arm_sim_test arm_sim)

# DDS integration tests: real service processes, each test on its own
# domain id (61–99), driven by twinctl or by the test as a DDS client, and
# waiting for a twin through its status (twinctl wait).
armtwin_test(services/twin_service_test armtwin_protocol)
armtwin_test(services/disturbance_service_test armtwin_protocol)
armtwin_test(services/qos_limits_test armtwin_protocol)
armtwin_test(services/twinctl_test)
armtwin_test(services/twin_filter_test armtwin_protocol)
armtwin_test(services/twin_client_test armtwin_protocol)
armtwin_test(services/dds_environment_test armtwin_dds_environment)
add_dependencies(dds_environment_test twin_service)
# In-process: the message conversions and checks, no participant.
armtwin_test(services/disturbance_rules_test LABEL unit armtwin_protocol)
# In-process: what the generated types take from the wire.
armtwin_test(services/wire_types_test LABEL unit armtwin::idl)
add_dependencies(twin_service_test twin_service)
add_dependencies(disturbance_service_test twin_service disturbance_service twinctl)
add_dependencies(qos_limits_test twin_service disturbance_service twinctl)
add_dependencies(twinctl_test twin_service twinctl arm_sim)
armtwin_test(services/agent_service_test nlohmann_json::nlohmann_json armtwin_agent_train)
add_dependencies(agent_service_test twin_service agent_service twinctl disturbance_service)
armtwin_test(services/security_test armtwin_protocol nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
# twin_view against hostile pages, networks and DDS writers: real processes.
armtwin_test(services/twin_view_test armtwin_protocol nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
add_dependencies(twin_view_test twin_service twin_view twinctl)
add_dependencies(security_test twin_service agent_service twinctl disturbance_service twin_view)
armtwin_test(services/deploy_test nlohmann_json::nlohmann_json)
add_dependencies(deploy_test twin_service agent_service twinctl)
armtwin_test(services/fleet_service_test nlohmann_json::nlohmann_json)
add_dependencies(fleet_service_test twin_service agent_service twinctl)
# A hostile client (flood_client) floods a twin while an evaluation runs.
add_executable(flood_client services/flood_client.cc)
target_link_libraries(flood_client PRIVATE armtwin_protocol CLI11::CLI11 armtwin_warnings)
armtwin_test(services/flood_test armtwin_protocol)
add_dependencies(flood_test twin_service agent_service twinctl flood_client)

# The layers' includes run one way (util -> sim -> agent/rl -> task -> train
# -> experiments), and no library includes Fast DDS.
add_test(NAME layers COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/layers_test.py ${PROJECT_SOURCE_DIR})
# scripts/report.py reads only the keys docs/schema/ documents.
add_test(NAME result_keys COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/result_keys_test.py ${PROJECT_SOURCE_DIR})
# docs/tools.md's option tables are what the tools' --help says.
add_test(NAME tools_doc COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/tools-doc.py --check
         --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR}/docs/tools.md)
# Every source path the CMake files name is in the container's build
# context (.dockerignore), where CI runs the suite.
add_test(NAME container_context COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/context_test.py
         ${PROJECT_SOURCE_DIR})
# scripts/error-bands.py puts known parts of a trace's error in their bands.
add_test(NAME error_bands COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/error_bands_test.py
         ${PROJECT_SOURCE_DIR})
set_tests_properties(layers result_keys tools_doc container_context error_bands PROPERTIES LABELS scripts)
set_tests_properties(container_context PROPERTIES SKIP_RETURN_CODE 77)

# Benchmarks: programs that print figures, never run as tests.
add_executable(sim_bench bench/sim_bench.cc)
target_link_libraries(sim_bench PRIVATE armtwin_sim_ode benchmark::benchmark armtwin_warnings)
# Only that it still runs (figures come from running it by hand).
add_test(NAME sim_bench_runs COMMAND sim_bench --benchmark_min_time=0.001)
set_tests_properties(sim_bench_runs PROPERTIES LABELS unit)

add_executable(dds_bench bench/dds_bench.cc)
target_link_libraries(dds_bench PRIVATE armtwin_protocol CLI11::CLI11 armtwin_warnings)
target_compile_definitions(dds_bench PRIVATE ARMTWIN_MAKE_PKI="${PROJECT_SOURCE_DIR}/scripts/make-pki.sh")
add_dependencies(dds_bench twin_service)

# What a twin pays for other twins' samples: 64 twin_service processes in
# one domain (domains 210-212), one driven, the CPU of the others.
add_executable(foreign_sample_bench bench/foreign_sample_bench.cc)
target_link_libraries(foreign_sample_bench PRIVATE armtwin_protocol CLI11::CLI11 armtwin_warnings)
add_dependencies(foreign_sample_bench twin_service)

# The best any controller can do on the late suite's constant case from the
# episode's start (an omniscient computed torque on the analytic twin).
add_executable(late_start_bound bench/late_start_bound.cc)
target_link_libraries(late_start_bound PRIVATE armtwin_sim armtwin_warnings)

add_executable(agent_bench bench/agent_bench.cc)
target_link_libraries(agent_bench PRIVATE armtwin_agent benchmark::benchmark armtwin_warnings)
target_compile_definitions(agent_bench PRIVATE ARMTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# scripts/run.sh, the main job, end to end with real processes (domains
# 110-113, 118, 119): a quick run, a failing one, an interrupted one, bad
# options, --external-services with no twin, --require-goals on a quick run,
# a quick run on three twins.
foreach(case quick failure interrupt usage external require_goals twins)
  add_test(NAME run_sh_${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_sh_test.sh ${CMAKE_BINARY_DIR} ${case})
  set_tests_properties(run_sh_${case} PROPERTIES TIMEOUT 900 LABELS scripts)
endforeach()

# scripts/seed-sweep.sh: two seeds of configs/smoke.yaml trained and
# evaluated in-process, two at a time (domains 125-126), and the table
# checked against each seed's own files.
add_test(NAME seed_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/seed_sweep_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(seed_sweep PROPERTIES TIMEOUT 600 LABELS scripts)

# agent_service survives SIGKILL: a small in-process training killed twenty
# times at seeded random moments (several during a checkpoint write) and
# resumed; every checkpoint loads, and the run ends as an uninterrupted one
# (domains 132-133).
add_test(NAME agent_kill_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/kill_resume_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(agent_kill_resume PROPERTIES TIMEOUT 900 LABELS scripts)

# cmake --install, then examples/custom_controller built against the
# installed package alone (find_package(armtwin)) and run.
add_test(NAME example_custom_controller
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/example_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(example_custom_controller PROPERTIES TIMEOUT 300 LABELS scripts)

# Across "hosts" without multicast: three network namespaces on a bridge,
# UDP only, discovery through the Fast DDS Discovery Server (domain 127); a
# short training and an evaluation equal the in-process ones bit for bit.
# Needs root and iproute2/iptables; skipped (exit 77) without them.
add_test(NAME netns_discovery_server COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/netns_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(netns_discovery_server PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS scripts)

# Lockstep through packet loss: two network namespaces on one veth pair, UDP
# only, 0-20 % of the datagrams dropped both ways (domains 134-135); a replay
# equals arm_sim's and a short training the in-process one, bit for bit.
# Needs root and iproute2/iptables; skipped (exit 77) without them.
add_test(NAME netns_packet_loss COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/loss_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(netns_packet_loss PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS scripts)

# twin_view in a real browser: eight realtime twins, twin_view and headless
# Chromium driven over the DevTools protocol (domain 107); the screenshot is
# build/twin_view_browser/twin_view.png. Skipped (exit 77) without Chromium.
add_test(NAME twin_view_browser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/twin_view_browser_test.py
                 --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --domain 107 --out ${CMAKE_BINARY_DIR}/twin_view_browser)
set_tests_properties(twin_view_browser PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS browser)

add_subdirectory(interop)  # other DDS vendors' clients (domains 129-131)

# Every test above has exactly one of the labels unit, dds, scripts,
# browser and container (ctest -L KIND runs one kind).
add_test(NAME test_labels
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/labels_test.py ${CMAKE_CTEST_COMMAND} ${CMAKE_BINARY_DIR})
set_tests_properties(test_labels PROPERTIES LABELS scripts)
