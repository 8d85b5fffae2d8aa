#pragma once
// Sparse LDL^T without pivoting, multifrontal and supernodal (Duff & Reid 1983; Liu 1992, SIAM Review 34,
// "The multifrontal method for sparse matrix solution"; the symbolic steps as in Davis 2006, "Direct Methods
// for Sparse Linear Systems", Ch. 4). The columns of L with the same structure are grouped into supernodes
// and factorised as dense blocks, so most of the work is dense matrix products (Eigen's GEMM) instead of the
// scalar sparse updates of a simplicial factorisation: on the RD's mixed systems about 2x faster at 9k
// equations and 3x at 171k (README, "How the solver works").
//
// The matrix comes already ordered for fill (the caller's AMD) as its upper triangle; the elimination tree
// is postordered here, which keeps the fill and makes every supernode's columns, and every subtree, contiguous.
// Like any LDL^T without pivoting it exists for symmetric quasi-definite matrices in any ordering; it reports
// a zero (or non-finite) pivot as a failure and leaves tiny pivots to the caller (vector_d()).
// All work memory is sized by analyze(): factorize() and solve() allocate nothing.
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <algorithm>
#include <vector>

namespace diaphragm::fem {

class SupernodalLdlt {
 public:
  using SparseMatrix = Eigen::SparseMatrix<double>;
  // Symbolic analysis of the pattern of `upper` (upper triangle with its diagonal, compressed, square).
  // `relax`: supernodes in a chain of the tree are merged while the merged one has at most this many
  // columns (explicit zeros traded for larger dense blocks); 0 keeps the fundamental supernodes.
  void analyze(const SparseMatrix& upper, int relax = 16);
  // Numeric factorisation of a matrix with the analysed pattern. False at a zero or non-finite pivot.
  bool factorize(const SparseMatrix& upper);
  // x = A^-1 b with the last factorisation; b and x are distinct vectors in the caller's ordering.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;
  // The pivots, in this solver's internal order (their signs give the inertia).
  const Eigen::VectorXd& vector_d() const { return d_; }
  Eigen::Index rows() const { return n_; }
  long supernodes() const { return static_cast<long>(first_.size()) - 1; }
  long factor_entries() const { return static_cast<long>(l_.size()); }  // stored entries of L (dense blocks)
  int widest_supernode() const {  // columns of the widest supernode
    int w = 0;
    for (std::size_t s = 0; s + 1 < first_.size(); ++s) w = std::max(w, first_[s + 1] - first_[s]);
    return w;
  }

 private:
  int n_ = 0;
  std::vector<int> q_;                    // caller's index -> internal (postordered) index
  std::vector<int> first_;                // supernode s holds the columns first_[s] .. first_[s+1]-1
  std::vector<int> rows_ptr_, rows_;      // rows of L below supernode s's columns, ascending
  std::vector<int> parent_;               // parent supernode, -1 at a root
  std::vector<long> block_;               // offset of supernode s's dense m x k block of L in l_
  std::vector<int> col_ptr_, col_rows_;   // lower triangle of the postordered matrix, by column
  std::vector<int> value_from_;           // for each of those entries, its index in upper.valuePtr()
  long max_front_ = 0, max_stack_ = 0;
  // Work memory (mutable: solve() is logically const).
  std::vector<double> l_, front_, x_, stack_;
  Eigen::VectorXd d_;
  mutable Eigen::VectorXd y_, t_;
  std::vector<int> pos_;
  std::vector<int> stack_sn_;
  std::vector<long> stack_at_;
};

}  // namespace diaphragm::fem
