# One library per display family.
add_subdirectory(common)
add_subdirectory(bitdepth)
add_subdirectory(tonemap)
add_subdirectory(hdr)
add_subdirectory(lightfield)
add_subdirectory(multiplanar)
add_subdirectory(curved)
add_subdirectory(filmic)
add_subdirectory(projector)
add_subdirectory(perceptual)
add_subdirectory(wall)

# register_builtin_families(): links every family into the CLI.
add_library(compdisp_families builtin_families.cpp)
add_library(compdisp::families ALIAS compdisp_families)
target_link_libraries(compdisp_families
  PUBLIC compdisp::framework
  PRIVATE compdisp::bitdepth compdisp::hdr compdisp::tonemap_family compdisp::lightfield compdisp::multiplanar
          compdisp::curved compdisp::filmic compdisp::projector compdisp::perceptual compdisp::wall compdisp::warnings)
