add_library(compdisp_curved surface.cpp params.cpp glsl.cpp generate.cpp simulate.cpp family.cpp)
add_library(compdisp::curved ALIAS compdisp_curved)
target_link_libraries(compdisp_curved
  PUBLIC compdisp::render compdisp::core compdisp::perception compdisp::report compdisp::framework compdisp::display_common
  PRIVATE compdisp::warnings compdisp::options)
