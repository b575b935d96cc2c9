add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE compdisp::perception compdisp::core benchmark::benchmark compdisp::warnings)

add_executable(bench_bitdepth bench_bitdepth.cpp)
target_link_libraries(bench_bitdepth PRIVATE compdisp::bitdepth benchmark::benchmark compdisp::warnings)

add_executable(bench_patterns bench_patterns.cpp)
target_link_libraries(bench_patterns PRIVATE compdisp::bitdepth benchmark::benchmark compdisp::warnings)

add_executable(bench_hdr bench_hdr.cpp)
target_link_libraries(bench_hdr PRIVATE compdisp::hdr benchmark::benchmark compdisp::warnings)
add_executable(bench_tonemap bench_tonemap.cpp)
target_link_libraries(bench_tonemap PRIVATE compdisp::tonemap_family benchmark::benchmark compdisp::warnings)
add_executable(bench_lightfield bench_lightfield.cpp)
target_link_libraries(bench_lightfield PRIVATE compdisp::lightfield benchmark::benchmark compdisp::warnings)
add_executable(bench_multiplanar bench_multiplanar.cpp)
target_link_libraries(bench_multiplanar PRIVATE compdisp::multiplanar benchmark::benchmark compdisp::warnings)

add_executable(bench_curved bench_curved.cpp)
target_link_libraries(bench_curved PRIVATE compdisp::curved benchmark::benchmark compdisp::warnings)

# The production benchmark's kernel rate (bench/bench_production.sh).
add_executable(bench_generate bench_generate.cpp)
target_link_libraries(bench_generate PRIVATE compdisp::tonemap_family compdisp::hdr compdisp::bitdepth compdisp::warnings)

add_executable(bench_wall bench_wall.cpp)
target_link_libraries(bench_wall PRIVATE compdisp::wall benchmark::benchmark compdisp::warnings)
target_include_directories(bench_wall PRIVATE ${PROJECT_SOURCE_DIR}/src)

add_executable(bench_filmic bench_filmic.cpp)
target_link_libraries(bench_filmic PRIVATE compdisp::filmic benchmark::benchmark compdisp::warnings)
