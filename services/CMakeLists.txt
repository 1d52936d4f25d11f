# Thin executables: argument parsing and a main() around sim/ (and, in later
# issues, agent/ and Fast DDS).
add_executable(arm_sim arm_sim/main.cc)
target_link_libraries(arm_sim PRIVATE armtwin_sim CLI11::CLI11 armtwin_warnings)
