add_executable(compdisp main.cpp cmd_info.cpp cmd_compare.cpp cmd_run.cpp cmd_demo.cpp cmd_bitdepth.cpp cmd_hdr.cpp
  cmd_tonemap.cpp cmd_lightfield.cpp cmd_multiplanar.cpp cmd_curved.cpp cmd_track_send.cpp cmd_view.cpp view_dependent_command.cpp
  finish_output.cpp)
target_link_libraries(compdisp PRIVATE compdisp::families compdisp::bitdepth compdisp::hdr compdisp::tonemap
  compdisp::lightfield compdisp::multiplanar compdisp::curved compdisp::render compdisp::displays compdisp::perception
  compdisp::report compdisp::core
  CLI11::CLI11 compdisp::warnings)
target_include_directories(compdisp PRIVATE ${PROJECT_SOURCE_DIR})
