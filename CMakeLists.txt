cmake_minimum_required(VERSION 3.25)
project(diaphragm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Deterministic floating point: no -ffast-math, no FMA contraction differences between TUs.
add_compile_options(-Wall -Wextra -ffp-contract=off)

option(DIAPHRAGM_FUZZ "build the libFuzzer harnesses (clang, scripts/fuzz.sh)" OFF)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(SuiteSparseLibs REQUIRED)   # cmake/FindSuiteSparseLibs.cmake
find_package(CGAL REQUIRED)
find_package(ZLIB REQUIRED)                # compressed binary VTU fields
find_package(tomlplusplus QUIET)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(SUNDIALS 6 REQUIRED)                             # CVODES: the lumped dynamic model (dynamics/)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)    # plots (common/plot.hpp)

configure_file(common/version.hpp.in ${CMAKE_BINARY_DIR}/generated/version.hpp @ONLY)

add_subdirectory(common)
add_subdirectory(materials)
add_subdirectory(mesh)
add_subdirectory(fem)
add_subdirectory(dynamics)
add_subdirectory(calib)
add_subdirectory(app)

enable_testing()
add_subdirectory(tests)
