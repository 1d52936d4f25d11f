cmake_minimum_required(VERSION 3.22)
project(custom_controller LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# armtwin::agent brings armtwin::sim, Eigen, ODE, yaml-cpp and the
# instruction-set flag the libraries were built with.
find_package(armtwin 0.1 REQUIRED)

add_executable(custom_controller main.cc)
target_link_libraries(custom_controller PRIVATE armtwin::agent)
