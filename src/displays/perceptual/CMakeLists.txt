# The `perceptual` family: display tricks measured by the observer model (docs/perceptual.md).
add_library(compdisp_perceptual params.cpp content.cpp apparent_resolution.cpp family.cpp)
add_library(compdisp::perceptual ALIAS compdisp_perceptual)
target_link_libraries(compdisp_perceptual
  PUBLIC compdisp::framework compdisp::core compdisp::perception compdisp::report compdisp::solvers
         compdisp::tonemap compdisp::tonemap_family
  PRIVATE compdisp::warnings)
