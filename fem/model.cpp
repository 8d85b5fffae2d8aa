#include "fem/model.hpp"

#include "common/error.hpp"

#include <cmath>
#include <stdexcept>

namespace diaphragm::fem {

std::string to_string(ElementType e) {
  switch (e) {
    case ElementType::TaylorHoodP2P1:
      return "p2p1";
    case ElementType::DisplacementP2:
      return "p2";
    case ElementType::DisplacementP1:
      return "p1";
  }
  return "?";
}

ElementType element_type_from_string(const std::string& s) {
  if (s == "p2p1") return ElementType::TaylorHoodP2P1;
  if (s == "p2") return ElementType::DisplacementP2;
  if (s == "p1") return ElementType::DisplacementP1;
  throw std::invalid_argument("unknown element '" + s + "' (p2p1, p2, p1)");
}

void Model::validate() const {
  if (!mesh || mesh->element_count() == 0) throw InputError("mesh", "no elements");
  if (!mesh->triangles.empty() && !mesh->quads.empty())
    throw InputError("mesh", "has both triangles and quadrilaterals; the solver takes one element family per mesh");
  if (!material) throw InputError("material", "missing");
  if (element != ElementType::TaylorHoodP2P1 && std::isinf(material->bulk_modulus()))
    throw InputError("element", "an incompressible material needs the mixed element p2p1");
  auto check_tag = [&](const std::string& tag, const char* key) {
    if (mesh->tag_index(tag) < 0) throw InputError(key, "the mesh has no edge tagged '" + tag + "'");
  };
  for (const auto& d : displacements) {
    check_tag(d.tag, "displacement.tag");
    if (d.component != kR && d.component != kZ) throw InputError("displacement.component", "must be r or z");
  }
  if (shaft && !shaft->tag.empty()) check_tag(shaft->tag, "shaft.tag");
  for (const auto& c : contacts) {
    check_tag(c.tag, "contact.tag");
    if (c.part.surface.empty()) throw InputError("contact.part", "rigid part '" + c.part.name + "' has no surface");
    if (c.part.moves_with_shaft && !shaft)
      throw InputError("contact.part", "rigid part '" + c.part.name + "' moves with the shaft, but there is no shaft");
  }
  if (liquid) check_tag(liquid->tag, "liquid.tag");
  if (!(contact.penalty_factor > 0)) throw InputError("contact.penalty_factor", "must be > 0");
  if (!(contact.gap_tolerance >= 0)) throw InputError("contact.gap_tolerance", "must be >= 0");
  if (!(contact.smoothing > 0 && contact.smoothing < 1)) throw InputError("contact.smoothing", "must be in (0, 1)");
}
}  // namespace diaphragm::fem
