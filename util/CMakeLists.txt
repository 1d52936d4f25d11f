# armtwin_util: what every layer shares and none owns: reading a file,
# writing one atomically, formatting numbers that read back exactly,
# asking Linux for a realtime process's settings.
armtwin_library(util
  file.cc
  format.cc
  realtime.cc
)
