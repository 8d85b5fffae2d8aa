#pragma once
// Small checks shared by the diaphragm builders' validate(): finite, positive / non-negative parameters,
// InputError keyed by the field name. Internal to mesh/.
#include "common/error.hpp"
#include "common/format.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace diaphragm::mesh::detail {

using diaphragm::num;

// The largest length a builder accepts (mm). A diaphragm of this tool is a few tens of millimetres; the bound
// stops a runaway number (1e300) before it reaches the geometry, where it would be blamed on another key.
inline constexpr double kMaxLength = 1000.0;

// unit: appended to the bound in the message ("must be > 0 mm, got -1"); empty for none.
inline void require_positive(double v, const char* key, const std::string& unit = "") {
  if (!std::isfinite(v)) throw InputError(key, "must be a finite number");
  if (!(v > 0)) throw InputError(key, "must be > 0" + (unit.empty() ? "" : " " + unit) + ", got " + num(v));
  if (v > kMaxLength) throw InputError(key, "must be at most " + num(kMaxLength) + " mm, got " + num(v));
}

// The thinnest wall or smallest diameter that is a rubber diaphragm's (mm): anything below it is almost
// certainly a length given in metres, and would otherwise be blamed on the mesh size it makes absurd.
inline constexpr double kMinPrimaryLength = 0.01;

// A primary dimension (a diameter, a wall): positive, at most kMaxLength, and not implausibly small.
inline void require_dimension(double v, const char* key, double smallest = kMinPrimaryLength) {
  require_positive(v, key, "mm");
  if (v < smallest)
    throw InputError(key, num(v) + " mm is smaller than any rubber diaphragm's " + key +
                              " (lengths are in mm: was it given in metres?)");
}

// A diameter: no diaphragm of this tool is under 1 mm across.
inline void require_diameter(double v, const char* key) { require_dimension(v, key, 1.0); }

inline void require_non_negative(double v, const char* key) {
  if (!std::isfinite(v)) throw InputError(key, "must be a finite number");
  if (v < 0) throw InputError(key, "must be >= 0, got " + num(v));
  if (v > kMaxLength) throw InputError(key, "must be at most " + num(kMaxLength) + " mm, got " + num(v));
}

// A finite coordinate within +-kMaxLength (mm).
inline void require_coordinate(double v, const char* key) {
  if (!std::isfinite(v)) throw InputError(key, "must be a finite number");
  if (std::abs(v) > kMaxLength) throw InputError(key, "must be within +-" + num(kMaxLength) + " mm, got " + num(v));
}

// A count in [lo, hi]: the bound is stated, and checked before anything is allocated.
inline void require_count(int v, int lo, int hi, const char* key) {
  if (v < lo || v > hi)
    throw InputError(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
}

}  // namespace diaphragm::mesh::detail
