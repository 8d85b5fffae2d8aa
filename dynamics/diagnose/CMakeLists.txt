file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(diaphragm_diagnose STATIC ${SOURCES})
target_include_directories(diaphragm_diagnose PUBLIC ${CMAKE_SOURCE_DIR})
# The discrepancy workflow on the dynamic model: Ipopt (MUMPS, no SuiteSparse) for the calibrations, threads
# for the experiments of one evaluation. No FE.
find_package(Threads REQUIRED)
target_link_libraries(diaphragm_diagnose PUBLIC diaphragm_dynamics diaphragm_common Eigen3::Eigen
  PRIVATE PkgConfig::IPOPT Threads::Threads)
