// libFuzzer harness: the parameter file reader (params.json: strict JSON, then the dynamic model's named
// parameters with their ranges).
#include "common/json_file.hpp"
#include "dynamics/parameter_file.hpp"
#include "tests/fuzz/fuzz_common.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  diaphragm::fuzz::expect_clean([&] {
    const auto j = diaphragm::parse_json_strict(text, "fuzz.json");
    const auto p = diaphragm::dynamics::parameters_from_json(j, "fuzz.json", text);
    (void)diaphragm::dynamics::to_json(p).dump();
  });
  return 0;
}
