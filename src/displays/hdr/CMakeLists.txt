add_library(compdisp_hdr params.cpp backlight.cpp dual_modulation.cpp evaluate.cpp family.cpp)
add_library(compdisp::hdr ALIAS compdisp_hdr)
target_link_libraries(compdisp_hdr
  PUBLIC compdisp::core compdisp::perception compdisp::report compdisp::framework compdisp::tonemap
  PRIVATE compdisp::warnings)
# No FP exception traps are used; without this GCC will not if-convert the
# per-pixel clamps and selects of the LCD compensation into vector code.
target_compile_options(compdisp_hdr PRIVATE -fno-trapping-math)
# The vector forms must round as the portable ones do: no fused multiply-adds
# where FMA-capable targets (the AVX-512 functions) would otherwise contract them.
target_compile_options(compdisp_hdr PRIVATE -ffp-contract=off)
