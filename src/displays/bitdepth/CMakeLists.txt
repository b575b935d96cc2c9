add_library(compdisp_bitdepth params.cpp patterns.cpp error_diffusion.cpp mixing.cpp evaluate.cpp family.cpp)
add_library(compdisp::bitdepth ALIAS compdisp_bitdepth)
target_link_libraries(compdisp_bitdepth
  PUBLIC compdisp::core compdisp::perception compdisp::report compdisp::framework
  PRIVATE compdisp::warnings)
# Error diffusion is exact and the same on every code path only if the compiler
# does not fuse a multiply and an add on its own (GCC does so by default in
# functions compiled for FMA targets); the kernels write their fused
# multiply-adds explicitly.
set_source_files_properties(error_diffusion.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
