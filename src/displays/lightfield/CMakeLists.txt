add_library(compdisp_lightfield geometry.cpp backlight.cpp operators.cpp params.cpp methods.cpp synth.cpp evaluate.cpp family.cpp)
add_library(compdisp::lightfield ALIAS compdisp_lightfield)
target_link_libraries(compdisp_lightfield
  PUBLIC compdisp::core compdisp::solvers compdisp::perception compdisp::report compdisp::framework
  PRIVATE compdisp::warnings)
