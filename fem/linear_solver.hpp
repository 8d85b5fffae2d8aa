#pragma once
// Sparse direct solvers from SuiteSparse behind one small interface. The symbolic analysis (fill-reducing
// ordering, elimination tree) is computed once for a sparsity pattern and reused by every later
// factorisation with the same pattern: across Newton iterations and load steps the pattern never changes.
#include <Eigen/SparseCore>

#include <memory>
#include <string>

namespace diaphragm::fem {

using Vector = Eigen::VectorXd;
using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major, compressed

struct LinearSolverStats {
  int analyses = 0, factorizations = 0, solves = 0;
  double analyze_seconds = 0, factorize_seconds = 0, solve_seconds = 0;
  // Symmetric indefinite solver only: factorisations handed to the LU fallback (tiny pivot, lost symmetry or
  // a solve failing its backward-error check), and the largest backward error of an accepted solve.
  int fallbacks = 0;
  double max_backward_error = 0;
};

// The inertia of the last factorisation A = L D L^T (Sylvester's law of inertia: the signs of D are the
// signs of A's eigenvalues). Unknown (-1) for an LU.
struct Inertia {
  int positive = -1, negative = -1, zero = -1;
  bool known() const { return negative >= 0; }
};

class LinearSolver {
 public:
  virtual ~LinearSolver() = default;
  // Factorise A (compressed). Re-runs the symbolic analysis only when A's pattern differs from the last
  // one analysed. Returns false when A is numerically singular (or, for Cholesky, not positive definite).
  virtual bool factorize(const SparseMatrix& A) = 0;
  // Solve with the last factorisation; false on failure.
  virtual bool solve(const Vector& b, Vector& x) = 0;
  virtual std::string name() const = 0;
  virtual Inertia inertia() const { return {}; }
  const LinearSolverStats& stats() const { return stats_; }

 protected:
  bool same_pattern(const SparseMatrix& A);
  LinearSolverStats stats_;

 private:
  Eigen::Index rows_ = -1, nnz_ = -1;
  std::vector<int> outer_, inner_;
};

// UMFPACK LU with partial pivoting: unsymmetric or symmetric-indefinite systems (mixed u-p, follower loads).
std::unique_ptr<LinearSolver> make_umfpack();
// CHOLMOD supernodal Cholesky: symmetric positive definite systems (displacement elements, conservative
// loads). If a factorisation reports "not positive definite" (past a limit point, say), the solver switches
// to UMFPACK for good rather than failing the step.
std::unique_ptr<LinearSolver> make_cholmod_with_fallback();
// Sparse LDL^T without pivoting (supernodal_ldlt.hpp: multifrontal, dense blocks, on an AMD ordering) for
// symmetric systems, definite or indefinite: the mixed u-p system is symmetric quasi-definite for a finite
// bulk modulus (displacement block positive definite at a stable state, pressure block negative definite),
// so an LDL^T exists in any symmetric ordering and D gives the inertia. Checked on every use: when A is not
// symmetric (to 1e-10 relative), a pivot is zero or tiny (|d| < 1e-13 max |a_ii|: the incompressible
// pressure block, a singular tangent at a limit point) or a solve's backward error exceeds 1e-10 after one
// step of iterative refinement, that system goes to UMFPACK's pivoting LU instead; after a fallback the next
// factorisations stay with the LU for a few rounds before LDL^T is tried again. The symbolic analysis and
// the permuted matrix are kept, so a factorisation allocates nothing proportional to the fill.
std::unique_ptr<LinearSolver> make_ldlt_with_fallback();
// "umfpack", "cholmod" (with fallback), "ldlt" (with fallback).
std::unique_ptr<LinearSolver> make_linear_solver(const std::string& name);

}  // namespace diaphragm::fem
