# The `wall` family: tiled display walls (Garuda) over a transport, in one process or under mpirun.
add_library(compdisp_wall params.cpp geometry.cpp cull.cpp city.cpp protocol.cpp session.cpp renderer.cpp
  mpi_transport.cpp family.cpp)
add_library(compdisp::wall ALIAS compdisp_wall)
target_link_libraries(compdisp_wall
  PUBLIC compdisp::framework compdisp::core compdisp::render compdisp::perception compdisp::report Eigen3::Eigen
  PRIVATE compdisp::warnings ${CMAKE_DL_LIBS} Threads::Threads)

# OpenMPI as a module loaded only under mpirun (mpi_transport.cpp): the compdisp
# binary does not load libmpi for every other command.
find_package(Threads REQUIRED)
# The C API through the C++ compiler (the project enables CXX only), without OpenMPI's C++ bindings.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  add_library(compdisp_wall_mpi MODULE mpi_plugin.cpp)
  target_include_directories(compdisp_wall_mpi PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(compdisp_wall_mpi PRIVATE MPI::MPI_CXX compdisp::options compdisp::warnings)
  set_target_properties(compdisp_wall_mpi PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
  install(TARGETS compdisp_wall_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/compdisp)
  add_dependencies(compdisp_wall compdisp_wall_mpi)
endif()
target_compile_definitions(compdisp_wall PRIVATE
  COMPDISP_WALL_MPI_PLUGIN_BUILD_PATH="${PROJECT_BINARY_DIR}/lib/compdisp_wall_mpi.so"
  COMPDISP_WALL_MPI_PLUGIN_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/compdisp/compdisp_wall_mpi.so")
