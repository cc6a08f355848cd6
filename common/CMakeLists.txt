# rcac_common: code shared by every process that depends on nothing else of ours.
add_library(rcac_common
  numpy_random.cpp
  png_image.cpp
  project_paths.cpp
)
target_include_directories(rcac_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rcac_common PRIVATE RCAC_HOME_DEFAULT="${RCAC_HOME_DEFAULT}")
target_link_libraries(rcac_common PUBLIC PNG::PNG OpenMP::OpenMP_CXX)
