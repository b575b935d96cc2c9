cmake_minimum_required(VERSION 3.25)
project(compdisp VERSION 0.1.0 DESCRIPTION "Computational display toolkit" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COMPDISP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COMPDISP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COMPDISP_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(COMPDISP_BUILD_PYTHON "Build the compdisp Python module (pybind11) into build/python (the libraries become PIC)" OFF)
option(COMPDISP_NATIVE "Tune for the build machine (-march=native) instead of the portable x86-64-v2 baseline" OFF)

# The Python module (python/) is a shared object that links the static
# libraries, so with it they are position-independent code (-fno-semantic-
# interposition lets gcc inline and call directly within a library as it does
# for PIE code). Off by default: PIC measured slower in the kernels
# (docs/performance.md, "Video and Python"), so a Python build is its own.
if(COMPDISP_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Warnings live in one INTERFACE target that every compdisp target links PRIVATE.
add_library(compdisp_warnings INTERFACE)
add_library(compdisp::warnings ALIAS compdisp_warnings)
target_compile_options(compdisp_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wno-restrict)  # GCC 12 false positive on std::string concatenation (GCC bug 105651)

# Optimisation flags for the hot loops; sanitizers replace them with debuggable ones.
add_library(compdisp_options INTERFACE)
add_library(compdisp::options ALIAS compdisp_options)
if(COMPDISP_SANITIZE)
  target_compile_options(compdisp_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1 -g)
  target_link_options(compdisp_options INTERFACE -fsanitize=address,undefined)
else()
  target_compile_options(compdisp_options INTERFACE $<$<CONFIG:Release>:-O3>)
endif()
if(COMPDISP_BUILD_PYTHON AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(compdisp_options INTERFACE -fno-semantic-interposition)
endif()
# x86-64-v2 (SSE4.2, every x86-64 CPU since 2009) gives the pixel loops 32-bit
# vector multiplies and unsigned compares that plain x86-64 (SSE2) lacks.
if(COMPDISP_NATIVE)
  target_compile_options(compdisp_options INTERFACE -march=native)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(compdisp_options INTERFACE -march=x86-64-v2)
endif()

find_package(OpenMP REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4 even when OpenCV is not
# installed; drop include paths that do not exist so CMake accepts the target.
foreach(_oiio_target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${_oiio_target})
    get_target_property(_oiio_inc ${_oiio_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_oiio_inc)
      set(_oiio_kept "")
      foreach(_dir IN LISTS _oiio_inc)
        if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
          list(APPEND _oiio_kept "${_dir}")
        endif()
      endforeach()
      set_target_properties(${_oiio_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_kept}")
    endif()
  endif()
endforeach()
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 3.3 CONFIG REQUIRED)

add_subdirectory(src/core)
add_subdirectory(src/perception)
add_subdirectory(src/report)
add_subdirectory(src/solvers)
add_subdirectory(src/render)
add_subdirectory(src/framework)
add_subdirectory(src/displays)
add_subdirectory(src/tonemap)
add_subdirectory(apps/compdisp)

if(COMPDISP_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COMPDISP_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(COMPDISP_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
