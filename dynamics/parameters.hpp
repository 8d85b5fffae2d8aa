#pragma once
// Named parameters of the lumped model. Every parameter is declared once (effects.cpp), by the effect whose
// law uses it: its name (the key in params.json's "dynamic_model" object), its unit in the file, its default,
// its physically valid range, how well a nominal value is known, and a one-line description. A ParameterSet
// holds values by name in the file's units (Table 6 units for the paper's symbols); the effects convert to the
// solver's units (mm, N, s) when they build their terms.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/config.hpp"

namespace diaphragm::dynamics {

// How well a nominal value is known (Ipopt bounds and Gaussian priors of a recalibration).
//   relative: the true value lies within nominal (1 -+ value), e.g. Kf +-10 % (datasheet);
//   factor:   within nominal / value .. nominal * value, e.g. cv within a factor 3;
//   none:     not a nominal value (an added effect's strength, which starts from its "off" value).
struct Uncertainty {
  enum class Kind { none, relative, factor };
  Kind kind = Kind::none;
  double value = 0;
  std::string reason;            // "datasheet", "weighed", "FE", ...
  std::string describe() const;  // "+-10 % (datasheet)", "within a factor 3 (hand-tuned)"
};

struct ParameterSpec {
  std::string name;          // "Kf": the paper's symbol, or the added effect's
  std::string unit;          // in the parameter file: "N/A", "kg", "N s/m", "-"
  double default_value = 0;  // Table 6 for the paper's model; the value that switches an added effect off
  Range range;               // physically valid values (validate() checks them)
  std::string description;   // one line: "VCM force constant B L_U (Eq. 3)"
  Uncertainty uncertainty;   // of a nominal value (paper parameters); none for added effects
  std::string effect;        // id of the effect that declares it (effects.hpp)
};

// Values by name, in insertion order (the parameter file's order). Names are not checked here; validate()
// (effects.hpp) checks a set against the declarations.
class ParameterSet {
 public:
  bool has(std::string_view name) const;
  // The value; throws InputError(name, "missing") when absent.
  double get(std::string_view name) const;
  // The value for writing, appended (0) when absent.
  double& operator[](std::string_view name);
  void set(std::string_view name, double value) { (*this)[name] = value; }
  void erase(std::string_view name);
  std::size_t size() const { return values_.size(); }
  const std::vector<std::pair<std::string, double>>& entries() const { return values_; }
  std::vector<std::string> names() const;
  bool operator==(const ParameterSet& o) const { return values_ == o.values_; }

 private:
  std::vector<std::pair<std::string, double>> values_;
};

}  // namespace diaphragm::dynamics
