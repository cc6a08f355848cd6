# rcac — top-level build: finds the Debian packages, sets the flags, adds one library per folder.
# Must never download anything at build time: every dependency is a Debian package found by find_package.
cmake_minimum_required(VERSION 3.25)
project(rcac VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RCAC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RCAC_TSAN "Build with ThreadSanitizer" OFF)
option(RCAC_NATIVE "Compile for this CPU (-march=native)" ON)

set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(RCAC_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(RCAC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RCAC_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(mujoco 2.2 REQUIRED CONFIG)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(spdlog REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(yaml-cpp REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# OSMesa alone provides the GL entry points MuJoCo's loader looks up; libGL must never be linked before it.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Where the binaries find the project's data (models, configs) unless RCAC_HOME overrides it.
set(RCAC_HOME_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}")

add_subdirectory(common)
add_subdirectory(ipc)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
