#include "materials/library.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "materials/volumetric.hpp"

#include <initializer_list>

namespace diaphragm::materials {

namespace {

constexpr const char* kLibraryFile = "materials/library.toml (built in)";

// The first of `keys` present in t, or nullptr.
const char* first_present(const ConfigTable& t, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (t.has(k)) return k;
  return nullptr;
}

}  // namespace

RubberSpec rubber_from_config(ConfigTable& t, std::string default_name) {
  const char* shore_key = first_present(t, {"shore_A", "kr"});
  const char* const_key = first_present(t, {"C10", "C01"});
  RubberSpec r;
  try {
    if (auto temp = t.subtable("temperature")) {
      // The rubber's constants at its temperature, interpolated in the user's table (no default ships: how
      // an HNBR grade softens with temperature is the grade's, measured). Linear between the rows; outside
      // the table is an error, not an extrapolation.
      if (t.has("library")) t.fail("temperature", "a temperature table needs kr (or no library): give shore_A or C10, C01 in the table");
      const double T = t.require_number("temperature_C", "the rubber's temperature (C), within [material.temperature]");
      const std::vector<double> Ts = temp->get_numbers("temperature_C", {}, "the table's temperatures (C), increasing");
      if (Ts.size() < 2) temp->fail("temperature_C", "needs at least two temperatures");
      for (std::size_t i = 1; i < Ts.size(); ++i)
        if (!(Ts[i] > Ts[i - 1])) temp->fail("temperature_C", "must increase");
      if (!(T >= Ts.front() && T <= Ts.back()))
        t.fail("temperature_C", "must lie within the table's " + num(Ts.front()) + " .. " + num(Ts.back()) + " C, got " + num(T));
      std::size_t i = 0;
      while (i + 2 < Ts.size() && T > Ts[i + 1]) ++i;
      const double w = (T - Ts[i]) / (Ts[i + 1] - Ts[i]);
      auto column = [&](const char* key, const char* doc) {
        const std::vector<double> v = temp->get_numbers(key, {}, doc);
        if (v.size() != Ts.size()) temp->fail(key, "needs one value per temperature (" + std::to_string(Ts.size()) + ")");
        return (1 - w) * v[i] + w * v[i + 1];
      };
      if (temp->has("shore_A")) {
        if (shore_key && t.has("shore_A")) t.fail("shore_A", "given by [material.temperature]; leave it out here");
        if (const_key) t.fail(const_key, "a Shore A table takes kr, not C10 and C01");
        const double sh = column("shore_A", "Shore A at each temperature");
        r = rubber_from_shore("", sh, t.require_number("kr", "C01 / C10, >= 0"));
        r.source = "Shore A " + num(sh, 4) + " at " + num(T) + " C, interpolated in [material.temperature]";
      } else {
        if (shore_key || const_key) t.fail(shore_key ? shore_key : const_key, "given by [material.temperature]; leave it out here");
        r.C10 = column("C10", "Mooney-Rivlin C10 at each temperature, MPa");
        r.C01 = temp->has("C01") ? column("C01", "Mooney-Rivlin C01 at each temperature, MPa") : 0.0;
        r.source = "C10, C01 at " + num(T) + " C, interpolated in [material.temperature]";
      }
      temp->finish();
    } else if (t.has("temperature_C")) {
      t.fail("temperature_C", "needs a [material.temperature] table of shore_A (or C10, C01) against temperature_C: no "
                              "default ships, the softening with temperature is the grade's to measure");
    } else if (t.has("library")) {
      if (const char* k = shore_key ? shore_key : const_key)
        t.fail(k, "give either a library material or its constants, not both");
      const std::string lib = t.get_string("library", "", "name of a built-in rubber", builtin_rubber_names());
      r = builtin_rubber(lib);
    } else if (shore_key && const_key) {
      t.fail(const_key, "give either shore_A and kr or C10 and C01, not both");
    } else if (shore_key) {
      const double s = t.require_number("shore_A", "Shore A hardness, in (0, 100)");
      const double kr = t.require_number("kr", "C01 / C10, >= 0");
      r = rubber_from_shore("", s, kr);
    } else if (const_key) {
      r.C10 = t.require_number("C10", "Mooney-Rivlin C10, MPa");
      r.C01 = t.get_number("C01", 0.0, "Mooney-Rivlin C01, MPa");
    } else {
      t.fail("shore_A", "missing: give shore_A and kr, or C10 and C01, or library");
    }
    if (r.name.empty()) r.name = default_name.empty() ? t.path() : default_name;
    r.name = t.get_string("name", r.name, "material name for reports");
    r.bulk_ratio = t.get_number("bulk_ratio", r.bulk_ratio, "K / mu");
    r.volumetric = t.get_string("volumetric", r.volumetric, "volumetric law U(J)",
                                {std::begin(kVolumetricLaws), std::end(kVolumetricLaws)});
    r.density = t.get_number("density", r.density, "density, g/cm^3");
    // In a file, tensile_strength = 0 is a mistake rather than "not known": leave the key out instead.
    if (auto ts = t.optional_number("tensile_strength", "tensile strength, MPa", Range::positive()))
      r.strength.tensile_strength = *ts;
    r.strength.safety_factor = t.get_number("safety_factor", r.strength.safety_factor, "on tensile strength");
    r.source = t.get_string("source", r.source, "citation or note");
    r.validate();
  } catch (const InputError& e) {
    t.rethrow(e);
  }
  t.finish();
  return r;
}

std::vector<std::string> builtin_rubber_names() {
  const KeyCatalogue::Paused data;
  return ConfigTable::parse_string(builtin_library_toml(), kLibraryFile).keys();
}

RubberSpec builtin_rubber(std::string_view name) {
  const KeyCatalogue::Paused data;  // the library's entries are data, not keys of the user's file
  ConfigTable lib = ConfigTable::parse_string(builtin_library_toml(), kLibraryFile);
  if (auto t = lib.subtable(name)) return rubber_from_config(*t, std::string(name));
  std::string known;
  for (const auto& k : lib.keys()) known += (known.empty() ? "" : ", ") + k;
  throw InputError("material", "unknown material '" + std::string(name) + "'; known: " + known);
}

RubberSpec read_material(ConfigTable& root) {
  auto t = root.subtable("material");
  if (!t) return builtin_rubber("HNBR70");
  return rubber_from_config(*t, "material");
}

}  // namespace diaphragm::materials
