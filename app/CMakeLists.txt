file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(diaphragm ${SOURCES})
target_link_libraries(diaphragm PRIVATE diaphragm_calib diaphragm_diagnose diaphragm_dynamics diaphragm_fem diaphragm_mesh diaphragm_materials
  diaphragm_common CLI11::CLI11)
