cmake_minimum_required(VERSION 3.22)
project(armtwin VERSION 0.1.0 LANGUAGES CXX)

# Release unless the user says otherwise: the twin and the learner are only
# useful optimised, and the benchmarks are meaningless without it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARMTWIN_BUILD_TESTS "Build the GoogleTest suite and the benchmarks" ON)
# The learner's small matrix products are 4-5x faster with the machine's own
# vector units (AVX2/AVX-512 and FMA) than with x86-64's baseline SSE2. Turn
# it off to build binaries for another CPU (a container image to ship).
option(ARMTWIN_NATIVE "Compile for this machine's CPU (-march=native)" ON)

# Sanitizers, for a build of its own (scripts/test-sanitized.sh): a comma
# list such as "address,undefined" compiles and links every target with
# -fsanitize=LIST. Undefined behaviour then aborts, so that a report fails
# its test instead of scrolling by. Empty (the default): no sanitizer.
set(ARMTWIN_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (empty: none)")
# libFuzzer targets (fuzz/, scripts/fuzz.sh): clang only. The project's
# libraries get the fuzzer's coverage and ASan+UBSan; the fuzz targets link
# libFuzzer's main.
option(ARMTWIN_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)
# Installed headers keep their folder: #include "sim/twin_session.h".
set(ARMTWIN_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/armtwin)

# armtwin_arch: the instruction set. Eigen's alignment and packet sizes must
# agree across translation units, so every target here is compiled alike,
# and a program built against the installed libraries gets the same flag
# through armtwin::sim.
add_library(armtwin_arch INTERFACE)
if(ARMTWIN_NATIVE)
  add_compile_options(-march=native)
  target_compile_options(armtwin_arch INTERFACE -march=native)
endif()

if(ARMTWIN_SANITIZE AND ARMTWIN_FUZZ)
  message(FATAL_ERROR "ARMTWIN_FUZZ sets its own sanitizers: leave ARMTWIN_SANITIZE empty")
endif()
if(ARMTWIN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ARMTWIN_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  set(ARMTWIN_SANITIZE "address,undefined")
  # Line tables, so that a crash's stack names file and line (cheap, unlike
  # -g); -Wno-unknown-warning-option: the project's GCC-only warning flags.
  add_compile_options(-fsanitize=fuzzer-no-link -gline-tables-only -Wno-unknown-warning-option)
endif()
if(ARMTWIN_SANITIZE)
  add_compile_options(-fsanitize=${ARMTWIN_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ARMTWIN_SANITIZE})
  if(ARMTWIN_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

# armtwin_library(NAME sources...): the installed library armtwin_NAME,
# known as armtwin::NAME in the build and to find_package(armtwin), with
# its headers included by folder ("NAME/x.h") and the project's warnings.
function(armtwin_library name)
  add_library(armtwin_${name} ${ARGN})
  add_library(armtwin::${name} ALIAS armtwin_${name})
  set_target_properties(armtwin_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(armtwin_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${ARMTWIN_INSTALL_INCLUDEDIR}>)
  target_link_libraries(armtwin_${name} PRIVATE $<BUILD_INTERFACE:armtwin_warnings>)
endfunction()

# Warnings for our own targets only (never for generated or system code).
add_library(armtwin_warnings INTERFACE)
target_compile_options(armtwin_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Woverloaded-virtual -Wconversion -Wno-sign-conversion
  # GCC 12 false positives inside Eigen's inlined vector code (its SSE and
  # AVX-512 loads of small dynamic vectors), reported against system
  # headers but attributed to whichever of our files inlines them.
  -Wno-array-bounds -Wno-maybe-uninitialized)

# Dependencies: all from Debian's archive (scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode>=0.16)
# twin_view's HTTP server (Debian's libcpp-httplib-dev, a compiled library).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
find_package(fastcdr 1 REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(spdlog 1.10 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(idl)
add_subdirectory(util)
add_subdirectory(sim)
add_subdirectory(agent)
add_subdirectory(services)
if(ARMTWIN_FUZZ)
  add_subdirectory(fuzz)
endif()

# cmake --install: the executables, the QoS profiles and scenarios they
# read, the sim and agent libraries with their headers, and a CMake package:
# find_package(armtwin) gives armtwin::sim and armtwin::agent.
include(cmake/install.cmake)

if(ARMTWIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED)
  find_package(benchmark 1.7 REQUIRED)
  add_subdirectory(tests)
endif()
