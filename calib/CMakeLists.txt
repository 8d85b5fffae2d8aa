file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(diaphragm_calib STATIC ${SOURCES})
target_include_directories(diaphragm_calib PUBLIC ${CMAKE_SOURCE_DIR})
# The characterisation fills the dynamic model's parameters (dynamics/); the static discrepancy workflow
# reuses the dynamic one's parameter maps and estimates (dynamics/diagnose/); Ipopt for the fits.
target_link_libraries(diaphragm_calib PUBLIC diaphragm_fem diaphragm_dynamics diaphragm_diagnose diaphragm_common Eigen3::Eigen PRIVATE PkgConfig::IPOPT)
