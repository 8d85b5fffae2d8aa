#include "fem/linear_solver.hpp"
#include "fem/supernodal_ldlt.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/UmfPackSupport>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace diaphragm::fem {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

bool LinearSolver::same_pattern(const SparseMatrix& A) {
  const int* o = A.outerIndexPtr();
  const int* in = A.innerIndexPtr();
  bool same = A.rows() == rows_ && A.nonZeros() == nnz_ && std::equal(o, o + A.outerSize() + 1, outer_.begin()) &&
              std::equal(in, in + A.nonZeros(), inner_.begin());
  if (!same) {
    rows_ = A.rows();
    nnz_ = A.nonZeros();
    outer_.assign(o, o + A.outerSize() + 1);
    inner_.assign(in, in + A.nonZeros());
  }
  return same;
}

namespace {

class Umfpack final : public LinearSolver {
 public:
  bool factorize(const SparseMatrix& A) override {
    auto t0 = std::chrono::steady_clock::now();
    // UMFPACK's solve reads the matrix again (Eigen keeps a pointer to it): own a copy, so that a solve
    // after the caller's matrix is gone (a predictor reusing the last factorisation) stays valid.
    A_ = A;
    if (!same_pattern(A_)) {
      lu_.analyzePattern(A_);
      ++stats_.analyses;
      stats_.analyze_seconds += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
    }
    lu_.factorize(A_);
    ++stats_.factorizations;
    stats_.factorize_seconds += seconds_since(t0);
    return lu_.info() == Eigen::Success;
  }
  bool solve(const Vector& b, Vector& x) override {
    auto t0 = std::chrono::steady_clock::now();
    x = lu_.solve(b);
    ++stats_.solves;
    stats_.solve_seconds += seconds_since(t0);
    return lu_.info() == Eigen::Success && x.allFinite();
  }
  std::string name() const override { return "umfpack"; }

 private:
  SparseMatrix A_;
  Eigen::UmfPackLU<SparseMatrix> lu_;
};

class CholmodWithFallback final : public LinearSolver {
 public:
  // "Not positive definite" is an expected outcome here (we fall back to LU), not a warning for the user.
  CholmodWithFallback() { llt_.cholmod().print = 0; }
  bool factorize(const SparseMatrix& A) override {
    if (fallback_) return fallback_->factorize(A);
    auto t0 = std::chrono::steady_clock::now();
    if (!same_pattern(A)) {
      llt_.analyzePattern(A);
      ++stats_.analyses;
      stats_.analyze_seconds += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
    }
    llt_.factorize(A);
    ++stats_.factorizations;
    stats_.factorize_seconds += seconds_since(t0);
    if (llt_.info() == Eigen::Success) return true;
    fallback_ = make_umfpack();  // not positive definite: an LU is still well defined
    return fallback_->factorize(A);
  }
  bool solve(const Vector& b, Vector& x) override {
    if (fallback_) return fallback_->solve(b, x);
    auto t0 = std::chrono::steady_clock::now();
    x = llt_.solve(b);
    ++stats_.solves;
    stats_.solve_seconds += seconds_since(t0);
    return llt_.info() == Eigen::Success && x.allFinite();
  }
  std::string name() const override { return fallback_ ? "cholmod->umfpack" : "cholmod"; }

 private:
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt_;
  std::unique_ptr<LinearSolver> fallback_;
};

class LdltWithFallback final : public LinearSolver {
 public:
  bool factorize(const SparseMatrix& A) override {
    auto t0 = std::chrono::steady_clock::now();
    if (!same_pattern(A)) {
      analyze(A);
      ++stats_.analyses;
      stats_.analyze_seconds += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
    }
    using_lu_ = false;
    if (lu_rounds_ > 0) {
      --lu_rounds_;
      return factor_lu(A);
    }
    const bool ok = factor_ldlt(A);
    ++stats_.factorizations;
    stats_.factorize_seconds += seconds_since(t0);
    if (ok) return true;
    ++stats_.fallbacks;
    lu_rounds_ = kLuRounds;
    return factor_lu(A);
  }

  bool solve(const Vector& b, Vector& x) override {
    if (using_lu_) return solve_lu(b, x);
    auto t0 = std::chrono::steady_clock::now();
    const Eigen::Index n = b.size();
    bp_.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) bp_[perm_[i]] = b[i];
    ldlt_.solve(bp_, xp_);
    double err = backward_error();
    if (!(err <= kBackwardTolerance)) {
      ldlt_.solve(res_, dx_);  // one step of iterative refinement
      xp_ += dx_;
      err = backward_error();
    }
    ++stats_.solves;
    stats_.solve_seconds += seconds_since(t0);
    if (!(err <= kBackwardTolerance)) {
      // The factorisation was too inaccurate for this system: redo it, and this solve, with the LU (of the
      // permuted matrix, rebuilt from its upper triangle: rare, so the allocation does not matter).
      ++stats_.fallbacks;
      lu_rounds_ = kLuRounds;
      const SparseMatrix full = upper_.selfadjointView<Eigen::Upper>();
      Vector yp;
      if (!factor_lu(full) || !solve_lu(bp_, yp)) return false;
      x.resize(n);
      for (Eigen::Index i = 0; i < n; ++i) x[i] = yp[perm_[i]];
      return x.allFinite();
    }
    stats_.max_backward_error = std::max(stats_.max_backward_error, err);
    x.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = xp_[perm_[i]];
    return x.allFinite();
  }

  std::string name() const override { return stats_.fallbacks > 0 ? "ldlt (umfpack fallback)" : "ldlt"; }
  Inertia inertia() const override { return using_lu_ ? Inertia{} : inertia_; }

 private:
  static constexpr double kSymmetryTolerance = 1e-10, kPivotTolerance = 1e-13, kBackwardTolerance = 1e-10;
  static constexpr int kLuRounds = 8;

  void analyze(const SparseMatrix& A) {
    const Eigen::Index n = A.rows();
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> pinv;
    Eigen::AMDOrdering<int>()(A, pinv);
    perm_.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) perm_[pinv.indices()[i]] = static_cast<int>(i);  // old -> new
    // The permuted upper triangle: entry (i, j) of A lands at (perm i, perm j) when perm i <= perm j.
    std::vector<Eigen::Triplet<double, int>> trip;
    trip.reserve(A.nonZeros() / 2 + n);
    for (int j = 0; j < A.outerSize(); ++j)
      for (int k = A.outerIndexPtr()[j]; k < A.outerIndexPtr()[j + 1]; ++k) {
        const int i = A.innerIndexPtr()[k];
        if (perm_[i] <= perm_[j]) trip.emplace_back(perm_[i], perm_[j], 0.0);
      }
    upper_.resize(n, n);
    upper_.setFromTriplets(trip.begin(), trip.end());
    upper_.makeCompressed();
    auto position = [&](int row, int col) {
      const int* begin = upper_.innerIndexPtr() + upper_.outerIndexPtr()[col];
      const int* end = upper_.innerIndexPtr() + upper_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - upper_.innerIndexPtr());
    };
    // Where each value of A goes (-1: the lower triangle), and where its transpose sits in A.
    to_upper_.assign(A.nonZeros(), -1);
    transpose_.assign(A.nonZeros(), -1);
    for (int j = 0; j < A.outerSize(); ++j)
      for (int k = A.outerIndexPtr()[j]; k < A.outerIndexPtr()[j + 1]; ++k) {
        const int i = A.innerIndexPtr()[k];
        if (perm_[i] <= perm_[j]) to_upper_[k] = position(perm_[i], perm_[j]);
        const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[i];
        const int* end = A.innerIndexPtr() + A.outerIndexPtr()[i + 1];
        const int* t = std::lower_bound(begin, end, j);
        if (t != end && *t == j) transpose_[k] = static_cast<int>(t - A.innerIndexPtr());
      }
    ldlt_.analyze(upper_);
  }

  bool factor_ldlt(const SparseMatrix& A) {
    const double* a = A.valuePtr();
    // Symmetry, every pair once (entries with no transpose in the pattern count in full), fused with the
    // scatter of the upper triangle: one pass over the values instead of two.
    double amax = 0, asym = 0;
    double* c = upper_.valuePtr();
    const Eigen::Index nnz = A.nonZeros();
    for (Eigen::Index k = 0; k < nnz; ++k) {
      const double v = a[k];
      amax = std::max(amax, std::abs(v));
      const int u = to_upper_[k], t = transpose_[k];
      if (u < 0) {  // lower triangle (after permutation): its pair is checked from the upper side
        if (t < 0) asym = std::max(asym, std::abs(v));
        continue;
      }
      c[u] = v;
      if (t < 0 || t != k) asym = std::max(asym, t < 0 ? std::abs(v) : std::abs(v - a[t]));
    }
    if (!(asym <= kSymmetryTolerance * amax)) return false;
    norm_inf_ = norm_inf();
    if (!ldlt_.factorize(upper_)) return false;
    double dmax = 0;  // the diagonal is the last entry of each column of the upper triangle
    for (Eigen::Index j = 0; j < upper_.cols(); ++j)
      dmax = std::max(dmax, std::abs(c[upper_.outerIndexPtr()[j + 1] - 1]));
    const auto& d = ldlt_.vector_d();
    inertia_ = {0, 0, 0};
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (!(std::abs(d[i]) > kPivotTolerance * dmax)) return false;
      (d[i] > 0 ? inertia_.positive : inertia_.negative)++;
    }
    return true;
  }

  // The LU's work counts in this solver's statistics.
  bool factor_lu(const SparseMatrix& A) {
    if (!lu_) lu_ = make_umfpack();
    using_lu_ = true;
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = lu_->factorize(A);
    ++stats_.factorizations;
    stats_.factorize_seconds += seconds_since(t0);
    return ok;
  }
  bool solve_lu(const Vector& b, Vector& x) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = lu_->solve(b, x);
    ++stats_.solves;
    stats_.solve_seconds += seconds_since(t0);
    return ok;
  }

  // Calls f(i, j, a_ij) for every entry (i, j) of the symmetric A, i <= j, from its stored upper triangle.
  template <class F>
  void for_each_upper(F&& f) const {
    const int* outer = upper_.outerIndexPtr();
    const int* inner = upper_.innerIndexPtr();
    const double* v = upper_.valuePtr();
    for (Eigen::Index j = 0; j < upper_.cols(); ++j)
      for (int k = outer[j]; k < outer[j + 1]; ++k) f(inner[k], static_cast<int>(j), v[k]);
  }

  // ||A||_inf of the factorised matrix, from its upper triangle: once per factorisation, not per solve.
  double norm_inf() {
    const Eigen::Index n = upper_.cols();
    row_abs_.setZero(n);
    for_each_upper([&](int i, int j, double a) {
      row_abs_[i] += std::abs(a);
      if (i != j) row_abs_[j] += std::abs(a);
    });
    return n > 0 ? row_abs_.maxCoeff() : 0.0;
  }

  // ||b - A x||_inf / (||A||_inf ||x||_inf + ||b||_inf) in the permuted space, A from its upper triangle;
  // leaves the residual in res_.
  double backward_error() {
    res_ = bp_;
    for_each_upper([&](int i, int j, double a) {
      res_[i] -= a * xp_[j];
      if (i != j) res_[j] -= a * xp_[i];
    });
    const double denom = norm_inf_ * xp_.lpNorm<Eigen::Infinity>() + bp_.lpNorm<Eigen::Infinity>();
    return denom > 0 ? res_.lpNorm<Eigen::Infinity>() / denom : 0.0;
  }

  std::vector<int> perm_, to_upper_, transpose_;
  SparseMatrix upper_;
  SupernodalLdlt ldlt_;
  Inertia inertia_;
  Vector bp_, xp_, dx_, res_, row_abs_;
  double norm_inf_ = 0;  // ||A||_inf of the last LDL^T-factorised matrix
  std::unique_ptr<LinearSolver> lu_;
  bool using_lu_ = false;
  int lu_rounds_ = 0;
};

}  // namespace

std::unique_ptr<LinearSolver> make_umfpack() { return std::make_unique<Umfpack>(); }
std::unique_ptr<LinearSolver> make_cholmod_with_fallback() { return std::make_unique<CholmodWithFallback>(); }
std::unique_ptr<LinearSolver> make_ldlt_with_fallback() { return std::make_unique<LdltWithFallback>(); }

std::unique_ptr<LinearSolver> make_linear_solver(const std::string& name) {
  if (name == "umfpack") return make_umfpack();
  if (name == "cholmod") return make_cholmod_with_fallback();
  if (name == "ldlt") return make_ldlt_with_fallback();
  throw std::invalid_argument("unknown linear solver '" + name + "' (umfpack, cholmod, ldlt)");
}

}  // namespace diaphragm::fem
