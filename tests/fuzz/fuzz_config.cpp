// libFuzzer harness: a configuration file, read as `characterise` reads it up to the meshing (the case tables,
// material, solver, contact, geometries with their validation, characterisation options).
#include "calib/case_config.hpp"
#include "fem/solver_config.hpp"
#include "materials/library.hpp"
#include "mesh/geometry_config.hpp"
#include "tests/fuzz/fuzz_common.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  diaphragm::fuzz::expect_clean([&] {
    auto root = diaphragm::ConfigTable::parse_string(text, "fuzz.toml");
    diaphragm::calib::check_case_tables(root);
    diaphragm::materials::read_material(root).make();
    diaphragm::fem::read_solver(root);
    diaphragm::fem::read_contact(root);
    diaphragm::mesh::read_geometries(root);
  });
  return 0;
}
