#include "dynamics/ode_integrator.hpp"

#include <cvodes/cvodes.h>
#include <cvodes/cvodes_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "common/error.hpp"

namespace diaphragm::dynamics {

void IntegratorOptions::validate() const {
  if (!(rtol > 0 && rtol < 1)) throw InputError("rtol", "must be in (0, 1)");
  if (!(atol > 0) || !std::isfinite(atol)) throw InputError("atol", "must be > 0");
  if (!(max_step >= 0) || !std::isfinite(max_step)) throw InputError("max_step", "must be >= 0 s (0: no limit)");
  if (max_steps < 1) throw InputError("max_steps", "must be >= 1");
  if (max_order < 1 || max_order > 5) throw InputError("max_order", "must be in [1, 5]");
}

std::string IntegratorOptions::describe() const {
  char b[256];
  std::snprintf(b, sizeof b,
                "CVODE %s BDF (max order %d), Newton + dense LU, rtol=%g atol=%g (x state scale) max_step=%g s "
                "kink_roots=%s",
                SUNDIALS_VERSION, max_order, rtol, atol, max_step, kink_roots ? "true" : "false");
  return b;
}

IntegratorStats& IntegratorStats::operator+=(const IntegratorStats& o) {
  steps += o.steps;
  rhs_evaluations += o.rhs_evaluations;
  jacobian_evaluations += o.jacobian_evaluations;
  error_test_failures += o.error_test_failures;
  nonlinear_failures += o.nonlinear_failures;
  restarts += o.restarts;
  kinks += o.kinks;
  sensitivity_rhs_evaluations += o.sensitivity_rhs_evaluations;
  return *this;
}

std::string IntegratorStats::brief() const {
  char b[200];
  std::snprintf(b, sizeof b, "%ld steps, %ld rhs, %ld Jacobians, %ld error-test failures, %ld restarts", steps,
                rhs_evaluations, jacobian_evaluations, error_test_failures, restarts);
  std::string s = b;
  if (sensitivity_rhs_evaluations > 0) s += ", " + std::to_string(sensitivity_rhs_evaluations) + " sensitivity rhs";
  return s;
}

struct OdeIntegrator::Impl {
  const DynamicModel& model;
  const Excitation& input;
  IntegratorOptions options;
  DynamicModel::Workspace ws;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, abstol = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  std::vector<double> breakpoints;
  std::size_t next_bp = 0;
  bool stop_time_set = false;
  IntegratorStats done;  // counters of the CVODE runs before the last (re)initialisation
  std::string last_error;
  // Sensitivities.
  SensitivitySystem sens;
  std::vector<DynamicModel::Workspace> ws_plus, ws_minus;
  std::vector<double> yp, ym, fp, fm;
  N_Vector* yS = nullptr;
  int Ns = 0;

  Impl(const DynamicModel& m, const Excitation& in, const IntegratorOptions& o) : model(m), input(in), options(o) {
    ws = model.workspace();
  }
  ~Impl() {
    if (yS) N_VDestroyVectorArray(yS, Ns);
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (abstol) N_VDestroy(abstol);
    if (ctx) SUNContext_Free(&ctx);
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->model.rhs(t, self->input.voltage(t), N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), self->ws);
    return 0;
  }
  // s_k' by directional differences (SensitivitySystem).
  static int sensitivity_rhs(int Ns, sunrealtype t, N_Vector y, N_Vector ydot, N_Vector* yS, N_Vector* ySdot,
                             void* user, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    const int n = self->model.size();
    const double U = self->input.voltage(t);
    const double* yv = N_VGetArrayPointer(y);
    for (int k = 0; k < Ns; ++k) {
      const auto& p = self->sens.parameters[static_cast<std::size_t>(k)];
      const double* s = N_VGetArrayPointer(yS[k]);
      double* out = N_VGetArrayPointer(ySdot[k]);
      for (int i = 0; i < n; ++i) {
        self->yp[i] = yv[i] + p.h_plus * s[i];
        self->ym[i] = yv[i] - p.h_minus * s[i];
      }
      p.plus->rhs(t, U, self->yp.data(), self->fp.data(), self->ws_plus[static_cast<std::size_t>(k)]);
      // One-sided from the nominal model: CVODES hands over f(t, y) itself.
      const double* fm = self->fm.data();
      if (p.minus == &self->model && p.h_minus == 0)
        fm = N_VGetArrayPointer(ydot);
      else
        p.minus->rhs(t, U, self->ym.data(), self->fm.data(), self->ws_minus[static_cast<std::size_t>(k)]);
      const double inv = 1.0 / (p.h_plus + p.h_minus);
      for (int i = 0; i < n; ++i) out[i] = (self->fp[i] - fm[i]) * inv;
    }
    return 0;
  }
  static int roots(sunrealtype t, N_Vector y, sunrealtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->model.kinks(t, self->input.voltage(t), N_VGetArrayPointer(y), g);
    return 0;
  }
  static void on_error(int code, const char* module, const char* function, char* msg, void* user) {
    (void)code;
    auto* self = static_cast<Impl*>(user);
    self->last_error = std::string(module) + "::" + function + ": " + msg;
  }

  void check(int flag, const char* what) const {
    if (flag < 0)
      throw std::runtime_error(std::string("CVODE setup failed in ") + what + " (flag " + std::to_string(flag) + ")");
  }

  IntegratorStats current() const {
    IntegratorStats s;
    long v = 0;
    CVodeGetNumSteps(mem, &v);
    s.steps = v;
    CVodeGetNumRhsEvals(mem, &v);
    s.rhs_evaluations = v;
    CVodeGetNumLinRhsEvals(mem, &v);
    s.rhs_evaluations += v;
    CVodeGetNumJacEvals(mem, &v);
    s.jacobian_evaluations = v;
    CVodeGetNumErrTestFails(mem, &v);
    s.error_test_failures = v;
    CVodeGetNumNonlinSolvConvFails(mem, &v);
    s.nonlinear_failures = v;
    if (Ns > 0) {
      CVodeGetSensNumRhsEvals(mem, &v);
      s.sensitivity_rhs_evaluations = v * Ns;
    }
    return s;
  }

  void restart(double t) {
    done += current();
    ++done.restarts;
    sunrealtype tr = 0;
    if (Ns > 0) check(CVodeGetSens(mem, &tr, yS), "CVodeGetSens");  // the sensitivities where y was returned
    check(CVodeReInit(mem, t, y), "CVodeReInit");
    if (Ns > 0) check(CVodeSensReInit(mem, CV_STAGGERED, yS), "CVodeSensReInit");
  }
};

OdeIntegrator::OdeIntegrator(const DynamicModel& model, const Excitation& input, const IntegratorOptions& options,
                             double t0, const std::vector<double>& y0, const SensitivitySystem* sensitivities)
    : impl_(std::make_unique<Impl>(model, input, options)), t_(t0), y_(y0) {
  options.validate();
  const int n = model.size();
  if (static_cast<int>(y0.size()) != n) throw std::invalid_argument("OdeIntegrator: initial state has the wrong size");
  Impl& m = *impl_;
  m.check(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create");
  m.y = N_VNew_Serial(n, m.ctx);
  m.abstol = N_VNew_Serial(n, m.ctx);
  for (int i = 0; i < n; ++i) {
    NV_Ith_S(m.y, i) = y0[i];
    NV_Ith_S(m.abstol, i) = options.atol * model.state_scales()[i];
  }
  m.mem = CVodeCreate(CV_BDF, m.ctx);
  if (!m.mem) throw std::runtime_error("CVodeCreate failed");
  m.check(CVodeSetErrHandlerFn(m.mem, &Impl::on_error, &m), "CVodeSetErrHandlerFn");
  m.check(CVodeInit(m.mem, &Impl::rhs, t0, m.y), "CVodeInit");
  m.check(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
  m.check(CVodeSVtolerances(m.mem, options.rtol, m.abstol), "CVodeSVtolerances");
  m.A = SUNDenseMatrix(n, n, m.ctx);
  m.LS = SUNLinSol_Dense(m.y, m.A, m.ctx);
  m.check(CVodeSetLinearSolver(m.mem, m.LS, m.A), "CVodeSetLinearSolver");
  m.check(CVodeSetMaxNumSteps(m.mem, options.max_steps), "CVodeSetMaxNumSteps");
  m.check(CVodeSetMaxOrd(m.mem, options.max_order), "CVodeSetMaxOrd");
  if (options.max_step > 0) m.check(CVodeSetMaxStep(m.mem, options.max_step), "CVodeSetMaxStep");
  if (options.kink_roots && model.kink_count() > 0)
    m.check(CVodeRootInit(m.mem, model.kink_count(), &Impl::roots), "CVodeRootInit");
  for (double b : input.breakpoints())
    if (b > t0) m.breakpoints.push_back(b);
  std::sort(m.breakpoints.begin(), m.breakpoints.end());
  if (sensitivities && !sensitivities->parameters.empty()) {
    m.sens = *sensitivities;
    m.Ns = static_cast<int>(m.sens.parameters.size());
    for (const auto& p : m.sens.parameters) {
      if (!p.plus || !p.minus || p.plus->size() != n || p.minus->size() != n || !(p.h_plus > 0) || !(p.h_minus >= 0) ||
          static_cast<int>(p.initial.size()) != n)
        throw std::invalid_argument(
            "OdeIntegrator: a sensitivity parameter's models, steps or initial values do not fit");
      m.ws_plus.push_back(p.plus->workspace());
      m.ws_minus.push_back(p.minus->workspace());
    }
    m.yp.resize(n), m.ym.resize(n), m.fp.resize(n), m.fm.resize(n);
    m.yS = N_VCloneVectorArray(m.Ns, m.y);
    for (int k = 0; k < m.Ns; ++k)
      for (int i = 0; i < n; ++i) NV_Ith_S(m.yS[k], i) = m.sens.parameters[static_cast<std::size_t>(k)].initial[i];
    m.check(CVodeSensInit(m.mem, m.Ns, CV_STAGGERED, &Impl::sensitivity_rhs, m.yS), "CVodeSensInit");
    std::vector<N_Vector> abs(static_cast<std::size_t>(m.Ns), m.abstol);
    m.check(CVodeSensSVtolerances(m.mem, options.rtol, abs.data()), "CVodeSensSVtolerances");
    m.check(CVodeSetSensErrCon(m.mem, m.sens.error_control ? SUNTRUE : SUNFALSE), "CVodeSetSensErrCon");
    s_.assign(static_cast<std::size_t>(m.Ns), std::vector<double>(static_cast<std::size_t>(n), 0.0));
    for (int k = 0; k < m.Ns; ++k)
      s_[static_cast<std::size_t>(k)] = m.sens.parameters[static_cast<std::size_t>(k)].initial;
  }
}

OdeIntegrator::~OdeIntegrator() = default;

void OdeIntegrator::advance(double t_out) {
  Impl& m = *impl_;
  if (t_out < t_) throw std::invalid_argument("OdeIntegrator::advance: time goes backwards");
  if (t_out == t_) return;
  while (true) {
    const bool has_bp = m.next_bp < m.breakpoints.size();
    const double bp = has_bp ? m.breakpoints[m.next_bp] : 0.0;
    const bool to_bp = has_bp && bp <= t_out;
    const double target = to_bp ? bp : t_out;
    // Never step across the next jump of the input. Past the last one, move the stop time out of the way:
    // SUNDIALS 6.4 keeps a reached stop time across CVodeReInit.
    if (has_bp || m.stop_time_set) {
      m.check(CVodeSetStopTime(m.mem, has_bp ? bp : std::numeric_limits<double>::max()), "CVodeSetStopTime");
      m.stop_time_set = has_bp;
    }
    sunrealtype tret = 0;
    const int flag = CVode(m.mem, target, m.y, &tret, CV_NORMAL);
    if (flag < 0) {
      char b[128];
      std::snprintf(b, sizeof b, "time integration failed at t = %.9g s: %s", static_cast<double>(tret),
                    CVodeGetReturnFlagName(flag));
      throw std::runtime_error(std::string(b) + (m.last_error.empty() ? "" : " (" + m.last_error + ")"));
    }
    if (flag == CV_ROOT_RETURN) {
      // A friction kink: restart so that the BDF history does not straddle the jump of the Jacobian.
      ++m.done.kinks;
      m.restart(tret);
      continue;
    }
    if (to_bp) {
      // The input jumps here: restart from the state reached at the breakpoint.
      ++m.next_bp;
      m.restart(bp);
      if (bp == t_out) break;
      continue;
    }
    break;
  }
  t_ = t_out;
  const double* y = N_VGetArrayPointer(m.y);
  std::copy(y, y + y_.size(), y_.begin());
  if (m.Ns > 0) {
    sunrealtype tret = 0;
    m.check(CVodeGetSens(m.mem, &tret, m.yS), "CVodeGetSens");
    for (int k = 0; k < m.Ns; ++k) {
      const double* s = N_VGetArrayPointer(m.yS[k]);
      std::copy(s, s + y_.size(), s_[static_cast<std::size_t>(k)].begin());
    }
  }
}

IntegratorStats OdeIntegrator::stats() const {
  IntegratorStats s = impl_->done;
  s += impl_->current();
  return s;
}

}  // namespace diaphragm::dynamics
