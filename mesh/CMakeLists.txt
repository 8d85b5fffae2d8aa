file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(diaphragm_mesh STATIC ${SOURCES})
target_include_directories(diaphragm_mesh PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(diaphragm_mesh PUBLIC diaphragm_common Eigen3::Eigen PRIVATE CGAL::CGAL PkgConfig::CAIRO ZLIB::ZLIB)
