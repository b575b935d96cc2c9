# The `compdisp` Python module (pybind11 from Debian: pybind11-dev, python3-dev,
# python3-numpy), built into build/python/compdisp/ so that
# PYTHONPATH=build/python python3 -c 'import compdisp' works from the build
# tree; `cmake --install` puts the package into Python's platform library folder.
# Debian's python3 is the one whose numpy and pytest the tests need (a pyenv
# python earlier on PATH has neither), so it is preferred when present.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "compdisp Python module: no Python development files, skipped")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(STATUS "compdisp Python module: pybind11 not found (pybind11-dev), skipped")
  return()
endif()

set(COMPDISP_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/compdisp)
# NO_EXTRAS: no LTO (a serial 15-part link on this machine) and no strip.
pybind11_add_module(compdisp_python MODULE NO_EXTRAS
  src/module.cpp src/families.cpp src/family_images.cpp src/numpy_image.cpp src/lightfield_extras.cpp)
target_include_directories(compdisp_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(compdisp_python PRIVATE
  compdisp::families compdisp::bitdepth compdisp::hdr compdisp::tonemap_family compdisp::lightfield
  compdisp::multiplanar compdisp::curved compdisp::filmic compdisp::projector compdisp::perceptual compdisp::wall
  compdisp::perception compdisp::solvers compdisp::core compdisp::warnings)
# pybind11's headers trip -Wshadow / -Wconversion of the project's warning set.
target_compile_options(compdisp_python PRIVATE -Wno-shadow -Wno-conversion -Wno-pedantic)
set_target_properties(compdisp_python PROPERTIES OUTPUT_NAME _compdisp LIBRARY_OUTPUT_DIRECTORY ${COMPDISP_PYTHON_DIR})
add_custom_command(TARGET compdisp_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/compdisp/__init__.py
          ${COMPDISP_PYTHON_DIR}/__init__.py
  COMMENT "compdisp Python package in ${COMPDISP_PYTHON_DIR}")

# Install: the package into lib/python3.N/dist-packages under the prefix
# (with the default /usr/local prefix, a folder on Debian's python3 path), or
# COMPDISP_PYTHON_INSTALL_DIR.
if(NOT COMPDISP_PYTHON_INSTALL_DIR)
  set(COMPDISP_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
install(TARGETS compdisp_python LIBRARY DESTINATION ${COMPDISP_PYTHON_INSTALL_DIR}/compdisp)
install(FILES compdisp/__init__.py DESTINATION ${COMPDISP_PYTHON_INSTALL_DIR}/compdisp)

# pytest from CTest (Debian's python3-pytest), one CTest test per test file.
if(COMPDISP_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE _py_missing OUTPUT_QUIET ERROR_QUIET)
  if(_py_missing)
    message(STATUS "compdisp Python tests: pytest or numpy missing for ${Python_EXECUTABLE} (python3-pytest, python3-numpy), skipped")
  elseif(COMPDISP_SANITIZE)
    # An ASan-built extension cannot be imported by an uninstrumented python
    # without LD_PRELOAD of the compiler's libasan, and then CPython's own
    # allocations (interned strings, arenas held to exit) are reported as
    # leaks; the C++ code under the module is covered by the GoogleTest
    # programs in this build, so the Python tests run in the Release build only.
    message(STATUS "compdisp Python tests: not run in the sanitizer build (see python/CMakeLists.txt)")
  else()
    file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
    foreach(_t IN LISTS _py_tests)
      get_filename_component(_name ${_t} NAME_WE)
      add_test(NAME python.${_name}
               COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_t})
      set_tests_properties(python.${_name} PROPERTIES
        ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COMPDISP_CLI=$<TARGET_FILE:compdisp>;OMP_NUM_THREADS=2"
        LABELS python)
    endforeach()
  endif()
endif()
