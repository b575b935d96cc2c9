# The `tonemap` family: the tone-mapping library (src/tonemap) behind the family contract.
add_library(compdisp_tonemap_family family.cpp)
add_library(compdisp::tonemap_family ALIAS compdisp_tonemap_family)
target_link_libraries(compdisp_tonemap_family
  PUBLIC compdisp::tonemap compdisp::framework compdisp::core compdisp::perception compdisp::report
  PRIVATE compdisp::warnings)
