cmake_minimum_required(VERSION 3.18)
project(rbpsim VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RBPSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RBPSIM_WITH_TORCH "Build src/pose (LibTorch) and the commands that need it" ON)
# Restrict a build to some modules (e.g. -DRBPSIM_ONLY="renderer;src/shapes") to
# iterate on one module quickly; core and app are always built.
set(RBPSIM_ONLY "" CACHE STRING "Semicolon list of module folders to build (empty = all)")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RbpsimHelpers)
include(RbpsimSanitize)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

# Modules in dependency order (architecture.md): core first, app last.
add_subdirectory(src/core)
foreach(module renderer src/shapes src/scene src/dataset src/pose src/eval src/baselines src/report
               src/harness src/coverage)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    if(RBPSIM_ONLY AND NOT module IN_LIST RBPSIM_ONLY)
      continue()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(src/app)

if(RBPSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Fuzz targets (libFuzzer with -DRBPSIM_FUZZ=ON; else seed-corpus runners for CTest).
if(RBPSIM_BUILD_TESTS OR RBPSIM_FUZZ)
  add_subdirectory(fuzz)
endif()
