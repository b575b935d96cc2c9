# Iterative solvers over matrix-free linear operators (SART, projected gradient,
# weighted multiplicative NTF / NMF).
add_library(compdisp_solvers solver.cpp sart.cpp projected_gradient.cpp ntf.cpp)
add_library(compdisp::solvers ALIAS compdisp_solvers)
target_link_libraries(compdisp_solvers
  PUBLIC compdisp::core
  PRIVATE compdisp::warnings)
