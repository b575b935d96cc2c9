# OpenGL 4.5 core through EGL (no window) and GLFW (a window with vsync), glvnd's libOpenGL;
# meshes through tinyobjloader (OBJ) and Assimp (glTF); embedded glTF images decoded by core/image_io.h.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(glfw3 3.3 CONFIG REQUIRED)
find_package(assimp 5 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_library(compdisp_render context.cpp window_context.cpp shader.cpp framebuffer.cpp camera.cpp scene.cpp
  gltf_loader.cpp image_player.cpp sync_player.cpp raycaster.cpp scene_renderer.cpp head_track.cpp udp_track.cpp viewer.cpp)
add_library(compdisp::render ALIAS compdisp_render)
target_link_libraries(compdisp_render
  PUBLIC compdisp::core Eigen3::Eigen OpenGL::OpenGL OpenGL::EGL Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE tinyobjloader::tinyobjloader glfw assimp::assimp compdisp::warnings)
