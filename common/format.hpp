#pragma once
// Number formatting for messages, reports and result files: one place instead of a copy per module.
// Output depends only on the value and the format (C locale), so result files stay byte-identical.
#include <cstdio>
#include <string>
#include <vector>

namespace diaphragm {

// printf-style formatting of numbers: format("%.4f mm", x), format("%g x + %g", k, b).
template <class... Args>
std::string format(const char* spec, Args... args) {
  char buf[256];
  const int n = std::snprintf(buf, sizeof buf, spec, args...);
  if (n < 0) return {};
  if (static_cast<std::size_t>(n) < sizeof buf) return std::string(buf, static_cast<std::size_t>(n));
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(big.data(), big.size(), spec, args...);
  big.resize(static_cast<std::size_t>(n));
  return big;
}

// A number with `digits` significant digits in the shortest form (printf %.<digits>g): num(0.1) = "0.1".
inline std::string num(double x, int digits = 6) { return format("%.*g", digits, x); }
// A number in scientific notation with `digits` decimals (printf %.<digits>e): sci(0.00123) = "1.23e-03".
inline std::string sci(double x, int digits = 2) { return format("%.*e", digits, x); }
// x rounded to `digits` significant digits, as num() prints it (JSON values that mean what they say).
inline double round_to(double x, int digits) { return std::stod(num(x, digits)); }

// Items as "a, b, c" (lists of keys or names in messages).
inline std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& x : items) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// A point as "(r, z)" with 6 significant digits.
inline std::string point(double r, double z) { return "(" + num(r) + ", " + num(z) + ")"; }

}  // namespace diaphragm
