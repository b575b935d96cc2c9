add_library(compdisp_hdr params.cpp backlight.cpp dual_modulation.cpp evaluate.cpp family.cpp)
add_library(compdisp::hdr ALIAS compdisp_hdr)
target_link_libraries(compdisp_hdr
  PUBLIC compdisp::core compdisp::perception compdisp::report compdisp::displays
  PRIVATE compdisp::warnings)
