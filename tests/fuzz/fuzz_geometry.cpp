// libFuzzer harness: the diaphragm builders. The bytes become the parameters of a rolling or corrugated
// diaphragm (doubles near the defaults, scaled, or raw); a valid one is built, normalised and meshed coarsely.
#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/geometry.hpp"
#include "mesh/mesher.hpp"
#include "mesh/rolling_diaphragm.hpp"
#include "tests/fuzz/fuzz_common.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace {

struct Bytes {
  const std::uint8_t* p;
  std::size_t n, i = 0;
  std::uint8_t byte() { return i < n ? p[i++] : 0; }
  // A default moved by a factor in [1/4, 4], or now and then a raw double (NaN, inf, huge, negative).
  double around(double def) {
    const std::uint8_t mode = byte();
    if (mode < 16 && i + 8 <= n) {
      double raw;
      std::memcpy(&raw, p + i, 8);
      i += 8;
      return raw;
    }
    return def * std::pow(4.0, (byte() - 127.5) / 127.5);
  }
  int count(int def, int hi) { return byte() < 32 ? static_cast<int>(byte()) - 16 : def + byte() % (hi + 1) - hi / 2; }
};

void mesh_coarsely(const diaphragm::mesh::Profile& p) {
  diaphragm::mesh::MeshOptions o;
  o.size = 1.0;
  o.min_elements_through_thickness = 1;
  diaphragm::mesh::generate_mesh(p, o);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b{data, size};
  diaphragm::fuzz::expect_clean([&] {
    if (b.byte() % 2 == 0) {
      diaphragm::mesh::RollingDiaphragm rd;
      rd.bore_diameter = b.around(rd.bore_diameter);
      rd.piston_diameter = b.around(rd.piston_diameter);
      rd.wall_thickness = b.around(rd.wall_thickness);
      rd.skirt_length = b.around(rd.skirt_length);
      rd.piston_offset = b.around(1.0) - 1.0;
      rd.flange_diameter = b.around(rd.flange_diameter);
      rd.flange_thickness = b.around(rd.flange_thickness);
      rd.fillet_radius = b.around(rd.fillet_radius);
      rd.skirt_bonded = b.byte() % 2;
      rd.validate();
      const auto p = diaphragm::mesh::normalized(rd.profile());
      for (const auto& part : rd.rigid_parts()) part.validate();
      mesh_coarsely(p);
    } else {
      diaphragm::mesh::CorrugatedDiaphragm cd;
      cd.clamp_diameter = b.around(cd.clamp_diameter);
      cd.centre_plate_diameter = b.around(cd.centre_plate_diameter);
      cd.thickness = b.around(cd.thickness);
      cd.corrugations = b.count(cd.corrugations, 8);
      cd.corrugation_depth = b.around(cd.corrugation_depth) * (b.byte() % 2 ? 1 : -1);
      cd.shape = static_cast<diaphragm::mesh::CorrugationShape>(b.byte() % 3);
      cd.inner_flat = b.around(cd.inner_flat);
      cd.outer_flat = b.around(cd.outer_flat);
      cd.clamp_width = b.around(cd.clamp_width);
      cd.fillet_radius = b.around(cd.fillet_radius);
      cd.flank_angle = b.around(cd.flank_angle);
      cd.corrugation_fillet = b.around(cd.corrugation_fillet);
      cd.pieces_per_wave = b.count(cd.pieces_per_wave, 32);
      cd.plate_thickness = b.around(cd.plate_thickness);
      cd.validate();
      const auto p = diaphragm::mesh::normalized(cd.profile());
      for (const auto& part : cd.rigid_parts()) part.validate();
      mesh_coarsely(p);
    }
  });
  return 0;
}
