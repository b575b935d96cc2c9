# Tone mapping: display-adaptive (Mantiuk, Daly, Kerofsky 2008) and global operators (docs/tonemap.md).
add_library(compdisp_tonemap display.cpp operators.cpp qp.cpp display_adaptive.cpp kernels.cpp tonemap.cpp glare.cpp countershading.cpp)
add_library(compdisp::tonemap ALIAS compdisp_tonemap)
target_link_libraries(compdisp_tonemap
  PUBLIC compdisp::core compdisp::perception compdisp::report Eigen3::Eigen
  PRIVATE compdisp::warnings)
# No floating-point exception traps are used; without them GCC if-converts
# the selects of the per-pixel loops and vectorizes them (fastmath.h).
target_compile_options(compdisp_tonemap PRIVATE -fno-trapping-math)
