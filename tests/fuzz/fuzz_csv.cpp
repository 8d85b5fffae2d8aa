// libFuzzer harness: the voltage series reader (`diaphragm dynamics --csv`).
#include "dynamics/excitation.hpp"
#include "tests/fuzz/fuzz_common.hpp"

#include <cstdint>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  diaphragm::fuzz::expect_clean([&] {
    const auto s = diaphragm::dynamics::parse_voltage_csv(in, "fuzz.csv");
    // A series that reads is usable: evaluate it across and beyond its span.
    for (int k = -1; k <= 11; ++k) (void)s.voltage(s.start() + (s.end() - s.start()) * k / 10.0);
  });
  return 0;
}
