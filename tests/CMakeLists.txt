include(GoogleTest)
# Per-test limit, s. An instrumented build (scripts/sanitize.sh: ASan + UBSan run the solver ~3x slower) raises it.
set(DIAPHRAGM_TEST_TIMEOUT 600 CACHE STRING "per-test timeout of the CTest suite, s")
# One test executable per tier/module folder: tests/<folder>/*.cpp -> test_<folder>, linking the given libraries.
function(diaphragm_add_test_dir dir)
  file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT SOURCES)
    return()
  endif()
  add_executable(test_${dir} ${SOURCES})
  target_link_libraries(test_${dir} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${dir} PRIVATE DIAPHRAGM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    DIAPHRAGM_BINARY="$<TARGET_FILE:diaphragm>")
  gtest_discover_tests(test_${dir} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${DIAPHRAGM_TEST_TIMEOUT})
endfunction()
set(FE_LIBS diaphragm_calib diaphragm_fem diaphragm_mesh diaphragm_materials diaphragm_common)
foreach(dir materials mesh fem verification calib app)
  diaphragm_add_test_dir(${dir} ${FE_LIBS})
endforeach()
# The lumped dynamic model's tests link the model alone: they build and run without CGAL, SuiteSparse or the FE.
diaphragm_add_test_dir(dynamics diaphragm_dynamics diaphragm_common)
# The discrepancy workflow: its library and the dataset generator (generator.cpp), nothing of the FE either.
diaphragm_add_test_dir(diagnose diaphragm_diagnose diaphragm_dynamics diaphragm_common)
add_executable(diagnose_make_dataset diagnose/tools/make_dataset.cpp diagnose/generator.cpp)
target_link_libraries(diagnose_make_dataset PRIVATE diaphragm_dynamics diaphragm_common)
# Tests that run the program need it built.
foreach(t test_app test_calib test_verification test_dynamics test_diagnose)
  if(TARGET ${t})
    add_dependencies(${t} diaphragm)
  endif()
endforeach()
# Acceptance: the dynamic model does not link the FE. Two checks that can fail:
#  - configure time: the link closure of diaphragm_dynamics (and test_dynamics) names no FE target, CGAL or
#    SuiteSparse library (cmake/LinkClosure.cmake);
#  - test time: the built test executable needs no such shared library (ldd), and the same check on the
#    program itself, which links the FE, finds them (so the check is not blind).
include(LinkClosure)
set(DYNAMICS_FORBIDDEN "diaphragm_fem;diaphragm_mesh;diaphragm_materials;diaphragm_calib;CGAL;SuiteSparse;umfpack;cholmod;gmp;mpfr")
foreach(t diaphragm_dynamics test_dynamics diaphragm_diagnose test_diagnose)
  diaphragm_link_closure(${t} closure)
  foreach(lib IN LISTS closure)
    foreach(bad IN LISTS DYNAMICS_FORBIDDEN)
      string(TOLOWER "${lib}" lib_lower)
      string(TOLOWER "${bad}" bad_lower)
      if(lib_lower MATCHES "${bad_lower}")
        message(FATAL_ERROR "${t} links ${lib}: the dynamic model must not link the FE, CGAL or SuiteSparse")
      endif()
    endforeach()
  endforeach()
endforeach()
set(LDD_FORBIDDEN "libCGAL|libgmp|libmpfr|libumfpack|libcholmod|libamd|libsuitesparseconfig|libcamd|libccolamd|libcolamd")
add_test(NAME dynamics_links_no_fe
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:test_dynamics> "-DFORBIDDEN=${LDD_FORBIDDEN}"
    -P ${CMAKE_SOURCE_DIR}/cmake/CheckNoLinks.cmake)
add_test(NAME dynamics_link_check_sees_fe
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:diaphragm> "-DFORBIDDEN=${LDD_FORBIDDEN}"
    -P ${CMAKE_SOURCE_DIR}/cmake/CheckNoLinks.cmake)
set_tests_properties(dynamics_link_check_sees_fe PROPERTIES WILL_FAIL TRUE)

# Fuzz harnesses replayed over their corpus (and built for libFuzzer by scripts/fuzz.sh).
add_subdirectory(fuzz)

# ParaView's reader (VTK's Python module) opens our compressed binary fields; skipped where it is absent.
add_test(NAME vtu_opens_in_vtk
  COMMAND sh -c "command -v python3 >/dev/null || exit 77; python3 -c 'import vtk' 2>/dev/null || { echo 'vtk Python module not available: skipped'; exit 77; }; d=$(mktemp -d) && $<TARGET_FILE:diaphragm> characterise ${CMAKE_SOURCE_DIR}/tests/data/characterise_small.toml --out $d/out -q >/dev/null && python3 ${CMAKE_SOURCE_DIR}/tests/scripts/vtu_paraview_smoke.py $(ls $d/out/fields/*.vtu | head -1); s=$?; rm -rf $d; exit $s")
set_tests_properties(vtu_opens_in_vtk PROPERTIES SKIP_RETURN_CODE 77)

# A small study as a Slurm job array with its dependent merge on a one-node Slurm started on localhost
# (scripts/slurm-localhost.sh installs slurm-wlm and munge with apt when absent), compared byte for byte with
# the local run; skipped where Slurm cannot be started (not root, no apt, daemons refused).
add_test(NAME study_on_slurm
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/slurm/study_on_slurm.sh $<TARGET_FILE:diaphragm> ${CMAKE_SOURCE_DIR})
set_tests_properties(study_on_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)

# The longest functions: docs/architecture.md lists them as scripts/long-functions.sh finds them, and a
# function over 100 lines says why in its comment (universal-ctags, from scripts/install-deps.sh).
add_test(NAME longest_functions_listed COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/long-functions.sh --check)
