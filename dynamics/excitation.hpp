#pragma once
// Coil voltages U(t) that drive the dynamic model: a sine (the paper's test: U = 1 + 2 sin(2 pi f t) V), a step
// and a measured or designed series read from CSV (t_s,U_V).
#include <memory>
#include <istream>
#include <string>
#include <vector>

namespace diaphragm::dynamics {

class Excitation {
 public:
  virtual ~Excitation() = default;
  virtual double voltage(double t) const = 0;  // V at t (s)
  // Times (s, increasing) where U jumps; the integrator stops and restarts there instead of stepping across.
  virtual std::vector<double> breakpoints() const { return {}; }
  virtual std::string describe() const = 0;
};

// U = offset + amplitude sin(2 pi f t). Throws InputError for f <= 0 or amplitude < 0.
class SineInput final : public Excitation {
 public:
  SineInput(double offset_v, double amplitude_v, double frequency_hz);
  double voltage(double t) const override;
  std::string describe() const override;
  double offset() const { return offset_; }
  double amplitude() const { return amplitude_; }
  double frequency() const { return f_; }
  double period() const { return 1.0 / f_; }

 private:
  double offset_, amplitude_, f_, omega_;
};

// U = before for t < t_step, after from t_step on.
class StepInput final : public Excitation {
 public:
  StepInput(double before_v, double after_v, double t_step_s);
  double voltage(double t) const override { return t < t_step_ ? before_ : after_; }
  std::vector<double> breakpoints() const override;
  std::string describe() const override;

 private:
  double before_, after_, t_step_;
};

// A periodic voltage by its harmonics: U = c0 + sum_k (a_k cos(k w t) + b_k sin(k w t)), w = 2 pi f (e.g. fitted
// to a measured drive, so that its noise does not drive the model).
class FourierInput final : public Excitation {
 public:
  // a, b: harmonics 1..H (same length). Throws InputError for f <= 0 or a non-finite coefficient.
  FourierInput(double frequency_hz, double c0, std::vector<double> a, std::vector<double> b);
  double voltage(double t) const override;
  std::string describe() const override;
  double frequency() const { return f_; }

 private:
  double f_, omega_, c0_;
  std::vector<double> a_, b_;
};

// Piecewise linear through (t_i, U_i); constant before the first and after the last point.
class SeriesInput final : public Excitation {
 public:
  // Throws InputError when there are no points, times are not strictly increasing or a value is not finite.
  SeriesInput(std::vector<double> t_s, std::vector<double> U_v, std::string source = "series");
  double voltage(double t) const override;
  std::string describe() const override;
  double start() const { return t_.front(); }
  double end() const { return t_.back(); }
  std::size_t size() const { return t_.size(); }

 private:
  std::vector<double> t_, U_;
  std::string source_;
};

// Reads a CSV with a header naming the columns t_s and U_V (others ignored; '#' lines and blank lines skipped).
// Throws ConfigError "FILE:LINE: ..." on a bad line, a missing column or a time that does not increase.
SeriesInput read_voltage_csv(const std::string& path);
// The same from a stream; `path` names the source in messages.
SeriesInput parse_voltage_csv(std::istream& in, const std::string& path);

}  // namespace diaphragm::dynamics
