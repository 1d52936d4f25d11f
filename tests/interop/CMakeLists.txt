# Clients of other DDS vendors against armtwin's twin (docs/interop.md).
#
# cyclone_interop: a C client on Eclipse Cyclone DDS 0.10, built from
# idl/armtwin.idl alone with Cyclone's idlc, finds a twin_service, replays
# a torque file in lockstep bit-identically to arm_sim, has a disturbance
# acknowledged and acting, and has hostile inputs rejected while the twin
# serves on (domain 129). Skipped (exit 77) without Cyclone DDS.

enable_language(C)

# FormatShortestDouble: doubles as armtwin's CSV files write them, in C.
add_library(armtwin_interop_format STATIC shortest_double.c)
target_include_directories(armtwin_interop_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(armtwin_interop_format PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_definitions(armtwin_interop_format PRIVATE _POSIX_C_SOURCE=200809L)
set(armtwin_c_warnings -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
target_compile_options(armtwin_interop_format PRIVATE ${armtwin_c_warnings})

# In-process: the C formatting against the C++ one.
armtwin_test(shortest_double_test LABEL unit armtwin_interop_format)

set(interop_test ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_interop_test.sh)
find_package(CycloneDDS 0.10 QUIET)
find_program(ARMTWIN_IDLC idlc)
if(CycloneDDS_FOUND AND ARMTWIN_IDLC)
  # The generated C lives in this build directory, never in the sources.
  idlc_generate(TARGET armtwin_cyclone_idl FILES ${PROJECT_SOURCE_DIR}/idl/armtwin.idl
                DEFAULT_EXTENSIBILITY final)
  add_executable(cyclone_client cyclone_client.c)
  set_target_properties(cyclone_client PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_definitions(cyclone_client PRIVATE _POSIX_C_SOURCE=200809L)
  target_compile_options(cyclone_client PRIVATE ${armtwin_c_warnings})
  target_link_libraries(cyclone_client PRIVATE armtwin_cyclone_idl armtwin_interop_format CycloneDDS::ddsc m)
  add_test(NAME cyclone_interop
           COMMAND bash ${interop_test} $<TARGET_FILE:twin_service> $<TARGET_FILE:arm_sim>
                   $<TARGET_FILE:cyclone_client> ${CMAKE_CURRENT_BINARY_DIR}/cyclone_interop)
else()
  add_test(NAME cyclone_interop COMMAND bash ${interop_test} --not-installed)
endif()
set_tests_properties(cyclone_interop PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS dds ${armtwin_dds_sanitizer_env})
