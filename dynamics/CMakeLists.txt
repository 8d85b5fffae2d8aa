file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(diaphragm_dynamics STATIC ${SOURCES})
target_include_directories(diaphragm_dynamics PUBLIC ${CMAKE_SOURCE_DIR})
# The lumped dynamic model knows no FE: Eigen, SUNDIALS CVODES (BDF with dense Newton, forward sensitivities)
# and common (configuration, JSON, plots) only. tests/CMakeLists.txt checks that no FE, CGAL or SuiteSparse
# library reaches it.
target_link_libraries(diaphragm_dynamics PUBLIC diaphragm_common Eigen3::Eigen
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
  SUNDIALS::sunlinsoldense_shared)
add_subdirectory(diagnose)
