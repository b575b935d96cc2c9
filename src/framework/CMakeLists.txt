# The framework every display family is written against: the contract
# (family.h), the registry and the one runner (runner.h), the metrics demo.
add_library(compdisp_framework runner.cpp metrics_demo.cpp)
add_library(compdisp::framework ALIAS compdisp_framework)
target_link_libraries(compdisp_framework
  PUBLIC compdisp::core compdisp::perception compdisp::report
  PRIVATE compdisp::warnings)
