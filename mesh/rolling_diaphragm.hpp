#pragma once
// Rolling (top-hat) diaphragm as mounted: the crown lies on the piston head, the inner wall on the piston
// side, a U-shaped convolution joins it to the outer wall on the bore, and a flange is clamped between the
// bore body and the sleeve. Reference configuration = mounted shape, taken stress-free (the turning inside out
// of a moulded hat is not modelled).
//
// Coordinates (mm): r radial, z axial; z = 0 is the clamp face the flange rests on (top face of the bore
// body); the liquid is on the +z side (crown top, inside the U, flange top inside the sleeve), the piston
// pushes towards +z. Tags: crown on the piston face `shaft`; piston-side and bore-side faces and the fold's
// outer face `contact` (the piston-side face `shaft` when skirt_bonded); liquid side `wetted`; flange faces
// under the sleeve and on the bore body `clamp`; flange rim `free`; r = 0 `axis`.
#include <vector>

#include "mesh/geometry.hpp"
#include "mesh/rigid.hpp"

namespace diaphragm::mesh {

struct RollingDiaphragm {
  // Defaults follow the reference design (Yang et al. 2025): a 16 mm bore (the sleeve's small end) and a piston
  // of about 10 mm, so the effective area pi/4 ((D + d)/2)^2 = 132.7 mm^2 is near kv1 = 133.6 mm^3/mm.
  double bore_diameter = 16.0;    // mm, bore the outer wall rolls on (> piston_diameter)
  double piston_diameter = 10.0;  // mm, piston (shaft head) the crown and the inner wall lie on
  double wall_thickness = 0.6;    // mm, crown, walls and convolution (0.5-0.8 typical for fabric-free HNBR);
                                  // < (bore - piston) / 4 so the U has an inner radius
  double skirt_length = 6.0;      // mm, depth of the convolution: from z = 0 down to the centre of the U bend
                                  // (needs >= stroke / 2 of roll-up room)
  double piston_offset = 0.0;     // mm, z of the piston face at zero stroke (the crown's underside)
  double flange_diameter = 22.0;  // mm, outer diameter of the clamped flange
  double flange_thickness = 0.6;  // mm, axial thickness of the flange
  double fillet_radius = 0.3;     // mm, radius of the piston head edge and of the bore and sleeve edges; the
                                  // diaphragm follows them (concentric outer fillets); 0 = sharp corners
  bool skirt_bonded = false;      // inner wall bonded to the piston side (tag shaft) instead of in contact
  // The natural state: false, the mounted shape is stress-free; true, the part was moulded as a top hat whose
  // skirt is a straight cylinder of mid-surface diameter moulded_diameter (0: the mean of bore and piston),
  // and mounting bent it into the U and stretched it round (calib/moulded_state.hpp builds the prestrain).
  bool moulded = false;
  double moulded_diameter = 0;  // mm, in [piston_diameter + wall_thickness, bore_diameter - wall_thickness]
  double moulded_mid_diameter() const {
    return moulded_diameter > 0 ? moulded_diameter : 0.5 * (bore_diameter + piston_diameter);
  }

  // Throws InputError keyed by the field name (e.g. "wall_thickness") when a value is out of range or the
  // parts do not fit together.
  void validate() const;
  // The cross-section (validated, counter-clockwise).
  Profile profile() const;
  // "piston" (piston, moves with the shaft), "bore" (bore, with the flange seat at z = 0), "sleeve" (flange,
  // clamping the flange from above). Their surfaces reach 2 mm beyond the diaphragm.
  std::vector<RigidPart> rigid_parts() const;
  double effective_area() const;  // mm^2, pi/4 ((D + d)/2)^2
  std::vector<FieldInfo> describe() const;
};

}  // namespace diaphragm::mesh
