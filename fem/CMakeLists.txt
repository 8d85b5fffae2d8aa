find_package(Threads REQUIRED)
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(diaphragm_fem STATIC ${SOURCES})
target_include_directories(diaphragm_fem PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(diaphragm_fem PUBLIC diaphragm_materials diaphragm_mesh diaphragm_common Eigen3::Eigen
  SuiteSparse::umfpack SuiteSparse::cholmod SuiteSparse::amd SuiteSparse::colamd SuiteSparse::suitesparseconfig Threads::Threads)
