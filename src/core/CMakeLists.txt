find_package(OpenEXR CONFIG REQUIRED)
find_package(PNG REQUIRED)

add_library(compdisp_core
  error.cpp memory.cpp image.cpp image_io.cpp quantize.cpp color.cpp config.cpp
  cpu_dispatch.cpp limits.cpp parallel.cpp progress.cpp console.cpp output_dir.cpp interrupt.cpp module_loader.cpp lightfield.cpp sequence.cpp test_patterns.cpp
  hdr_scenes.cpp content_options.cpp video.cpp
  codecs/reader.cpp codecs/exr.cpp codecs/png.cpp codecs/oiio_loader.cpp codecs/video_loader.cpp)
add_library(compdisp::core ALIAS compdisp_core)
target_include_directories(compdisp_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(compdisp_core PUBLIC COMPDISP_VERSION="${PROJECT_VERSION}")
target_link_libraries(compdisp_core
  PUBLIC nlohmann_json::nlohmann_json fmt::fmt OpenMP::OpenMP_CXX compdisp::options
  PRIVATE OpenEXR::OpenEXR PNG::PNG ${CMAKE_DL_LIBS} compdisp::warnings)

# OpenImageIO as a module loaded on first use (core/codecs/oiio_plugin.h): the
# formats other than PNG and OpenEXR, and resampling. Not linked into any
# program, so that a process that touches only PNG and EXR does not pay for
# loading OpenImageIO's ~250 shared libraries at start.
include(GNUInstallDirs)
add_library(compdisp_oiio MODULE codecs/oiio_plugin.cpp)
target_include_directories(compdisp_oiio PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(compdisp_oiio PRIVATE OpenImageIO::OpenImageIO compdisp::options compdisp::warnings)
set_target_properties(compdisp_oiio PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden)
install(TARGETS compdisp_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/compdisp)
add_dependencies(compdisp_core compdisp_oiio)
target_compile_definitions(compdisp_core PRIVATE
  COMPDISP_OIIO_PLUGIN_BUILD_PATH="${PROJECT_BINARY_DIR}/lib/compdisp_oiio.so"
  COMPDISP_OIIO_PLUGIN_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/compdisp/compdisp_oiio.so")

# FFmpeg (libavformat, libavcodec, libswscale) as a module loaded on first
# use (core/codecs/video_plugin.h): video input and output. Like OpenImageIO,
# not linked into any program, so that process start does not load FFmpeg.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
add_library(compdisp_video MODULE codecs/video_plugin.cpp)
target_include_directories(compdisp_video PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(compdisp_video PRIVATE PkgConfig::FFMPEG compdisp::options compdisp::warnings)
set_target_properties(compdisp_video PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden)
install(TARGETS compdisp_video LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/compdisp)
add_dependencies(compdisp_core compdisp_video)
set_source_files_properties(codecs/video_loader.cpp PROPERTIES COMPILE_DEFINITIONS
  "COMPDISP_VIDEO_PLUGIN_BUILD_PATH=\"${PROJECT_BINARY_DIR}/lib/compdisp_video.so\";COMPDISP_VIDEO_PLUGIN_INSTALL_PATH=\"${CMAKE_INSTALL_FULL_LIBDIR}/compdisp/compdisp_video.so\"")
