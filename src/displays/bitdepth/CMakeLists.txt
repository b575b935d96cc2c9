add_library(compdisp_bitdepth params.cpp patterns.cpp error_diffusion.cpp mixing.cpp evaluate.cpp family.cpp)
add_library(compdisp::bitdepth ALIAS compdisp_bitdepth)
target_link_libraries(compdisp_bitdepth
  PUBLIC compdisp::core compdisp::perception compdisp::report compdisp::displays
  PRIVATE compdisp::warnings)
