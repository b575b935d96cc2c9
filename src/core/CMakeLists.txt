add_library(compdisp_core
  error.cpp memory.cpp image.cpp image_io.cpp quantize.cpp color.cpp config.cpp
  cpu_dispatch.cpp limits.cpp parallel.cpp progress.cpp output_dir.cpp lightfield.cpp sequence.cpp test_patterns.cpp hdr_scenes.cpp
  content_options.cpp)
add_library(compdisp::core ALIAS compdisp_core)
target_include_directories(compdisp_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(compdisp_core PUBLIC COMPDISP_VERSION="${PROJECT_VERSION}")
target_link_libraries(compdisp_core
  PUBLIC nlohmann_json::nlohmann_json fmt::fmt OpenMP::OpenMP_CXX compdisp::options
  PRIVATE OpenImageIO::OpenImageIO compdisp::warnings)
