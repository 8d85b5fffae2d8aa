# Fuzz harnesses (libFuzzer) for the input readers: the configuration (TOML), the diaphragm builders, the
# voltage series (CSV), the parameter file (JSON) and the DXF section reader. scripts/fuzz.sh builds them with clang and
# -fsanitize=fuzzer; in every build they are also linked with a replay driver and run over the seed corpus
# and every past finding (tests/fuzz/corpus/<harness>/), as ordinary tests.
set(FUZZ_HARNESSES config geometry csv json dxf)
set(FUZZ_LIBS_config diaphragm_calib)
set(FUZZ_LIBS_geometry diaphragm_mesh)
set(FUZZ_LIBS_csv diaphragm_dynamics)
set(FUZZ_LIBS_json diaphragm_dynamics)
set(FUZZ_LIBS_dxf diaphragm_mesh)
set(FUZZ_SEEDS_config ${CMAKE_SOURCE_DIR}/examples ${CMAKE_SOURCE_DIR}/tests/data)
set(FUZZ_SEEDS_json ${CMAKE_SOURCE_DIR}/examples/table6_params.json)
foreach(h ${FUZZ_HARNESSES})
  add_executable(fuzz_replay_${h} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${h}.cpp ${CMAKE_CURRENT_SOURCE_DIR}/replay_driver.cpp)
  target_link_libraries(fuzz_replay_${h} PRIVATE ${FUZZ_LIBS_${h}})
  target_include_directories(fuzz_replay_${h} PRIVATE ${CMAKE_SOURCE_DIR})
  add_test(NAME fuzz_replay_${h}
           COMMAND fuzz_replay_${h} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h} ${FUZZ_SEEDS_${h}})
  if(DIAPHRAGM_FUZZ)
    add_executable(fuzz_${h} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${h}.cpp)
    target_link_libraries(fuzz_${h} PRIVATE ${FUZZ_LIBS_${h}})
    target_include_directories(fuzz_${h} PRIVATE ${CMAKE_SOURCE_DIR})
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
