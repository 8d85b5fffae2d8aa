// libFuzzer harness: the DXF reader (`[[profile]] dxf = ...`). A drawing that reads and chains is normalised
// as the mesher would take it.
#include "mesh/dxf.hpp"
#include "tests/fuzz/fuzz_common.hpp"

#include <cstdint>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  diaphragm::fuzz::expect_clean([&] {
    const auto d = diaphragm::mesh::read_dxf(in, "fuzz.dxf");
    const auto p = diaphragm::mesh::profile_from_dxf(d, {}, "fuzz.dxf");
    (void)diaphragm::mesh::normalized(p);
  });
  return 0;
}
