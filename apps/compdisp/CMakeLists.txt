add_executable(compdisp main.cpp cmd_info.cpp cmd_compare.cpp cmd_demo.cpp cmd_list.cpp family_command.cpp
  cmd_lightfield.cpp cmd_track_send.cpp cmd_view.cpp cmd_video.cpp)
target_link_libraries(compdisp PRIVATE compdisp::families compdisp::wall compdisp::lightfield compdisp::render compdisp::framework
  compdisp::perception compdisp::report compdisp::core
  CLI11::CLI11 compdisp::warnings)
target_include_directories(compdisp PRIVATE ${PROJECT_SOURCE_DIR})
