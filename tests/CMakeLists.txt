include(GoogleTest)

# One test program per module; CTest sees every GoogleTest case separately.
function(compdisp_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main compdisp::warnings)
  # Passive OpenMP waiting: ctest runs two test programs at once on two cores, and
  # spinning workers would starve each other.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endfunction()

compdisp_test(core_tests
  SOURCES core/image_test.cpp core/color_test.cpp core/quantize_test.cpp core/image_io_test.cpp
          core/config_test.cpp core/lightfield_test.cpp core/parallel_test.cpp core/output_dir_test.cpp
          core/cpu_dispatch_test.cpp core/content_options_test.cpp core/codecs_test.cpp core/input_limits_test.cpp
          core/fault_paths_test.cpp
  LIBS compdisp::core OpenImageIO::OpenImageIO)  # OpenImageIO: files the tests make, and the codecs' reference

compdisp_test(perception_tests
  SOURCES perception/pu21_test.cpp perception/gsdf_test.cpp perception/metrics_test.cpp perception/flip_test.cpp
          perception/observer_test.cpp
  LIBS compdisp::perception)

compdisp_test(report_tests SOURCES report/report_test.cpp LIBS compdisp::report)

compdisp_test(bitdepth_tests SOURCES bitdepth/patterns_test.cpp bitdepth/mixing_test.cpp
  bitdepth/error_diffusion_reference_test.cpp bitdepth/family_test.cpp LIBS compdisp::bitdepth)
# The reference error diffusion compares bits with the library's: no fusing of
# multiply-adds behind the code's back (COMPDISP_NATIVE builds target FMA CPUs).
set_source_files_properties(bitdepth/error_diffusion_reference_test.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# CLI tests run the real binary: bad input, messages, exit codes, no partial output.
compdisp_test(cli_tests SOURCES cli/cli_test.cpp cli/bitdepth_cli_test.cpp cli/hdr_cli_test.cpp cli/tonemap_cli_test.cpp
  cli/lightfield_cli_test.cpp cli/multiplanar_cli_test.cpp cli/track_cli_test.cpp cli/curved_cli_test.cpp
  cli/grammar_test.cpp cli/filmic_cli_test.cpp cli/projector_cli_test.cpp cli/perceptual_cli_test.cpp cli/wall_cli_test.cpp
  cli/video_cli_test.cpp cli/fault_paths_cli_test.cpp cli/thread_determinism_cli_test.cpp
  LIBS compdisp::core)
target_compile_definitions(cli_tests PRIVATE COMPDISP_BIN="$<TARGET_FILE:compdisp>" COMPDISP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_tests compdisp)

compdisp_test(hdr_tests SOURCES hdr/hdr_test.cpp hdr/hdr_flip_test.cpp hdr/hdr_family_test.cpp hdr/lut_test.cpp LIBS compdisp::hdr)
target_compile_definitions(hdr_tests PRIVATE COMPDISP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

compdisp_test(tonemap_tests SOURCES tonemap/operators_test.cpp tonemap/display_adaptive_test.cpp tonemap/content_test.cpp
  tonemap/family_test.cpp tonemap/countershading_test.cpp
  LIBS compdisp::tonemap_family)
target_include_directories(tonemap_tests PRIVATE ${PROJECT_SOURCE_DIR})

compdisp_test(solvers_tests SOURCES solvers/solvers_test.cpp LIBS compdisp::lightfield compdisp::solvers)
compdisp_test(lightfield_tests SOURCES lightfield/lightfield_test.cpp lightfield/family_test.cpp LIBS compdisp::lightfield)
target_include_directories(cli_tests PRIVATE ${PROJECT_SOURCE_DIR})

compdisp_test(render_tests SOURCES render/camera_test.cpp render/raycaster_test.cpp render/gl_test.cpp
  render/udp_track_test.cpp render/gltf_test.cpp render/viewer_test.cpp render/content_fit_test.cpp
  render/input_limits_test.cpp
  LIBS compdisp::render compdisp::perception)
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR})

# The window tests (and the CLI's `view`) need an X server: run them under
# xvfb-run where it is installed (make test, CI), else against $DISPLAY; they
# skip with a message only when no display can be opened.
add_executable(window_tests render/window_test.cpp render/sync_player_test.cpp cli/view_cli_test.cpp)
target_link_libraries(window_tests PRIVATE compdisp::render compdisp::perception compdisp::core GTest::gtest
  GTest::gtest_main compdisp::warnings)
target_include_directories(window_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(window_tests PRIVATE COMPDISP_BIN="$<TARGET_FILE:compdisp>" COMPDISP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(window_tests compdisp)
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_test(NAME window_tests COMMAND ${XVFB_RUN} -a -s "-screen 0 1024x768x24 -noreset" $<TARGET_FILE:window_tests>)
else()
  add_test(NAME window_tests COMMAND window_tests)
endif()
set_tests_properties(window_tests PROPERTIES LABELS unit ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 300)

compdisp_test(multiplanar_tests SOURCES multiplanar/generate_test.cpp multiplanar/family_test.cpp LIBS compdisp::multiplanar)
target_include_directories(multiplanar_tests PRIVATE ${PROJECT_SOURCE_DIR})

compdisp_test(curved_tests SOURCES curved/curved_test.cpp curved/family_test.cpp LIBS compdisp::curved)
target_include_directories(curved_tests PRIVATE ${PROJECT_SOURCE_DIR})

compdisp_test(filmic_tests SOURCES filmic/stages_test.cpp filmic/family_test.cpp filmic/motion_blur_test.cpp LIBS compdisp::filmic)
target_include_directories(filmic_tests PRIVATE ${PROJECT_SOURCE_DIR})
compdisp_test(projector_tests SOURCES projector/model_test.cpp projector/calibration_test.cpp projector/family_test.cpp projector/interop_test.cpp
  LIBS compdisp::projector)
target_include_directories(projector_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(projector_tests PRIVATE COMPDISP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
compdisp_test(perceptual_tests SOURCES perceptual/apparent_resolution_test.cpp perceptual/glare_test.cpp LIBS compdisp::perceptual compdisp::hdr)
target_include_directories(perceptual_tests PRIVATE ${PROJECT_SOURCE_DIR})

compdisp_test(wall_tests SOURCES wall/wall_test.cpp wall/family_test.cpp LIBS compdisp::wall)
target_include_directories(wall_tests PRIVATE ${PROJECT_SOURCE_DIR})
# The wall under mpirun (5 ranks on loopback, then a killed rank); skipped (77) without mpirun.
add_test(NAME wall_mpirun COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/wall/mpirun_test.sh $<TARGET_FILE:compdisp> ${PROJECT_SOURCE_DIR})
set_tests_properties(wall_mpirun PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 400 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
