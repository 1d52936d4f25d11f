# armtwin_util: what every layer shares and none owns: reading a file,
# writing one atomically, formatting numbers that read back exactly,
# asking Linux for a realtime process's settings, and the schema of a
# config struct (util/schema.h) with its archives (YAML in util/schema_yaml.h).
armtwin_library(util
  file.cc
  format.cc
  text.cc
  realtime.cc
  schema_yaml.cc
)
# yaml-cpp, Eigen and nlohmann-json are public: util/schema_yaml.h,
# util/schema.h and util/schema_json.h, public headers, include them.
target_link_libraries(armtwin_util PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json)
