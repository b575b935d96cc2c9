# The registry every family plugs into, and the family-independent metrics demo.
add_library(compdisp_displays registry.cpp metrics_demo.cpp)
add_library(compdisp::displays ALIAS compdisp_displays)
target_link_libraries(compdisp_displays
  PUBLIC compdisp::core compdisp::perception compdisp::report
  PRIVATE compdisp::warnings)

# One library per display family.
add_subdirectory(bitdepth)
add_subdirectory(hdr)
add_subdirectory(lightfield)
add_subdirectory(multiplanar)
add_subdirectory(curved)

# register_builtin_families(): links every family into the CLI.
add_library(compdisp_families builtin_families.cpp)
add_library(compdisp::families ALIAS compdisp_families)
target_link_libraries(compdisp_families
  PUBLIC compdisp::displays
  PRIVATE compdisp::bitdepth compdisp::hdr compdisp::tonemap compdisp::lightfield compdisp::multiplanar
          compdisp::curved compdisp::warnings)
