# libFuzzer harnesses for every parser that reads user files (docs/hardening.md).
# A project of its own, configured into a separate build folder with clang:
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
# (`make fuzz` does that, then runs every harness on its corpus.) The project's
# libraries are compiled here again with -fsanitize=fuzzer-no-link plus ASan and
# UBSan, so the fuzzer sees their coverage and every memory or UB error aborts.
cmake_minimum_required(VERSION 3.25)
project(compdisp_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (libFuzzer); found ${CMAKE_CXX_COMPILER_ID}")
endif()

# Debug: no -O3 from compdisp::options; -O1 keeps the fuzzer fast and the stacks readable.
set(CMAKE_BUILD_TYPE Debug CACHE STRING "" FORCE)
set(_fuzz_sanitizers "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer")
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} -O1 -g -fsanitize=fuzzer-no-link ${_fuzz_sanitizers}")
set(CMAKE_CXX_FLAGS_DEBUG "")
set(COMPDISP_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(COMPDISP_BUILD_BENCH OFF CACHE BOOL "" FORCE)
set(COMPDISP_BUILD_PYTHON OFF CACHE BOOL "" FORCE)
add_subdirectory(.. compdisp EXCLUDE_FROM_ALL)

# Two files hold AVX-512 kernels under `#pragma GCC target`, which clang ignores
# (and clang does not carry a function's target attribute into its lambdas), so
# here they are compiled with the instruction sets enabled for the whole file.
# The harnesses only parse and validate: those kernels never run, but the build
# host must have AVX-512 for the binaries to be safe to run at all.
file(READ /proc/cpuinfo _cpuinfo)
if(NOT _cpuinfo MATCHES "avx512vbmi")
  message(WARNING "this host lacks AVX-512 (VBMI): fuzz_display links kernels compiled for it")
endif()
# -O0: those kernels never run here, and at -O1 with ASan the two files take most of the fuzz build.
set(_avx512 -O0 -mavx512f -mavx512bw -mavx512vl -mavx512dq -mavx512vbmi -mavx2 -mfma -mbmi -mbmi2 -mpopcnt)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/../src/displays/bitdepth/error_diffusion.cpp
  DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../src/displays/bitdepth PROPERTIES COMPILE_OPTIONS "${_avx512}")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/../src/displays/hdr/dual_modulation.cpp
  DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../src/displays/hdr PROPERTIES COMPILE_OPTIONS "${_avx512}")

# One harness: fuzz_NAME from NAME.cpp, linked with libFuzzer's main.
function(compdisp_fuzzer name)
  add_executable(fuzz_${name} ${name}.cpp fuzz_util.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

compdisp_fuzzer(display compdisp::families compdisp::bitdepth compdisp::hdr compdisp::tonemap_family
                compdisp::lightfield compdisp::multiplanar compdisp::curved compdisp::filmic compdisp::projector compdisp::perceptual
                compdisp::wall)
target_compile_definitions(fuzz_display PRIVATE COMPDISP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
compdisp_fuzzer(scene compdisp::render)
compdisp_fuzzer(lightfield_manifest compdisp::core)
compdisp_fuzzer(head_track compdisp::render)
compdisp_fuzzer(head_packet compdisp::render)
# The image harness turns off OpenImageIO's fallback to every reader (LibRaw's
# set-up alone made it ~20 inputs/s): it fuzzes the reader the extension names.
# (By name: the imported target needs the root project's include-path clean-up.)
compdisp_fuzzer(image compdisp::core OpenImageIO)
compdisp_fuzzer(lut compdisp::hdr)
compdisp_fuzzer(wall_messages compdisp::wall)
compdisp_fuzzer(mpcdi compdisp::projector)
