# armtwin_util: what every layer shares and none owns: reading a file,
# writing one atomically, formatting numbers that read back exactly.
add_library(armtwin_util
  file.cc
  format.cc
)
add_library(armtwin::util ALIAS armtwin_util)
set_target_properties(armtwin_util PROPERTIES EXPORT_NAME util)
target_include_directories(armtwin_util PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${ARMTWIN_INSTALL_INCLUDEDIR}>)
target_link_libraries(armtwin_util PRIVATE $<BUILD_INTERFACE:armtwin_warnings>)
