# What several display families share, once: the view-dependent families' viewer flags.
add_library(compdisp_display_common viewer_options.cpp)
add_library(compdisp::display_common ALIAS compdisp_display_common)
target_link_libraries(compdisp_display_common
  PUBLIC compdisp::framework compdisp::render compdisp::core
  PRIVATE compdisp::warnings)
