# libFuzzer targets, one per parser of outside input (docs/testing.md,
# "Fuzzing"). Built with -DARMTWIN_FUZZ=ON and clang: the top level then
# compiles every library with -fsanitize=fuzzer-no-link,address,undefined,
# and each target here links libFuzzer's main (-fsanitize=fuzzer).
# scripts/fuzz.sh configures, builds and runs them.
#
#   twin_samples  what twin_service takes from the wire: CDR samples of
#                 JointCommand, EpisodeReset and Disturbance, in a stream
#   checkpoint    a checkpoint file, as agent_service loads one
#   yaml          every YAML loader: training config, twin config, scenario,
#                 fleet file, controller gains, load envelope
#   csv           the torque CSV reader (arm_sim, twinctl replay) and the
#                 trajectory CSV (--trajectory-file)
#   twin_view_request  what twin_view takes from a browser: POST bodies,
#                 request heads through its guard, query values

# armtwin_fuzzer(NAME libs...): fuzz/NAME_fuzzer.cc as bin/fuzz_NAME.
function(armtwin_fuzzer name)
  add_executable(fuzz_${name} ${name}_fuzzer.cc)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} armtwin_warnings)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE ARMTWIN_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(fuzz_all fuzz_${name})
endfunction()

# scripts/fuzz.sh builds this target alone, not the services or the tests.
add_custom_target(fuzz_all)

armtwin_fuzzer(twin_samples armtwin_protocol)
armtwin_fuzzer(checkpoint armtwin_agent_train)
armtwin_fuzzer(yaml armtwin_agent_experiments)
armtwin_fuzzer(csv armtwin_sim)
armtwin_fuzzer(twin_view_request armtwin_twin_view)

# The DDS seeds (fuzz/corpus/twin_samples/) are serialized samples, written
# by this program: build-fuzz/bin/fuzz_seeds fuzz/corpus/twin_samples
add_executable(fuzz_seeds seeds.cc)
target_include_directories(fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_seeds PRIVATE armtwin_protocol armtwin_warnings)
add_dependencies(fuzz_all fuzz_seeds)
