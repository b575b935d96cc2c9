# The `filmic` family: a real-time filmic post-processing stack (Farouk 2013), CPU reference.
add_library(compdisp_filmic params.cpp cube_lut.cpp lens.cpp dof.cpp motion_blur.cpp motion_reference.cpp flare.cpp grade.cpp pipeline.cpp content.cpp
  family.cpp)
add_library(compdisp::filmic ALIAS compdisp_filmic)
target_link_libraries(compdisp_filmic
  PUBLIC compdisp::render compdisp::tonemap compdisp::core compdisp::perception compdisp::report compdisp::framework
  PRIVATE compdisp::warnings compdisp::options)
