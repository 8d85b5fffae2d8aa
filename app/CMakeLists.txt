file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(diaphragm ${SOURCES})
target_link_libraries(diaphragm PRIVATE diaphragm_calib diaphragm_diagnose diaphragm_dynamics diaphragm_fem diaphragm_mesh diaphragm_materials
  diaphragm_common CLI11::CLI11)
# MPI for `study run --mpi` (sites without job arrays), only when Debian's OpenMPI (libopenmpi-dev) is
# present; without it the option says so and everything else is unchanged.
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  target_link_libraries(diaphragm PRIVATE MPI::MPI_CXX)
  target_compile_definitions(diaphragm PRIVATE DIAPHRAGM_HAVE_MPI=1)
  message(STATUS "diaphragm: MPI found (study run --mpi)")
else()
  message(STATUS "diaphragm: no MPI: study run --mpi is not available")
endif()
