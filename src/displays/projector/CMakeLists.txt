# The `projector` family: a projector-camera simulation and the methods checked through it.
add_library(compdisp_projector model.cpp structured_light.cpp photometric.cpp defocus.cpp mpcdi.cpp splash.cpp params.cpp family.cpp)
add_library(compdisp::projector ALIAS compdisp_projector)
# MPCDI interop: XML through expat, .mpcdi archives through minizip.
find_package(EXPAT REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)
target_link_libraries(compdisp_projector
  PUBLIC compdisp::framework compdisp::core compdisp::perception compdisp::report compdisp::solvers Eigen3::Eigen
  PRIVATE compdisp::warnings EXPAT::EXPAT PkgConfig::MINIZIP)
