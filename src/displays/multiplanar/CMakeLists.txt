add_library(compdisp_multiplanar facets.cpp generate.cpp params.cpp evaluate.cpp family.cpp)
add_library(compdisp::multiplanar ALIAS compdisp_multiplanar)
target_link_libraries(compdisp_multiplanar
  PUBLIC compdisp::render compdisp::core compdisp::perception compdisp::report compdisp::framework compdisp::display_common
  PRIVATE compdisp::warnings)
