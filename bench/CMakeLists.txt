add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE compdisp::perception compdisp::core benchmark::benchmark compdisp::warnings)

add_executable(bench_bitdepth bench_bitdepth.cpp)
target_link_libraries(bench_bitdepth PRIVATE compdisp::bitdepth benchmark::benchmark compdisp::warnings)

add_executable(bench_patterns bench_patterns.cpp)
target_link_libraries(bench_patterns PRIVATE compdisp::bitdepth benchmark::benchmark compdisp::warnings)

add_executable(bench_multiplanar bench_multiplanar.cpp)
target_link_libraries(bench_multiplanar PRIVATE compdisp::multiplanar benchmark::benchmark compdisp::warnings)
