# OpenGL 4.5 core through EGL (no window) and glvnd's libOpenGL; meshes through tinyobjloader.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(tinyobjloader CONFIG REQUIRED)

add_library(compdisp_render context.cpp shader.cpp framebuffer.cpp camera.cpp scene.cpp raycaster.cpp
  scene_renderer.cpp head_track.cpp)
add_library(compdisp::render ALIAS compdisp_render)
target_link_libraries(compdisp_render
  PUBLIC compdisp::core Eigen3::Eigen OpenGL::OpenGL OpenGL::EGL ${CMAKE_DL_LIBS}
  PRIVATE tinyobjloader::tinyobjloader compdisp::warnings)
