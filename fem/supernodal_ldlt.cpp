#include "fem/supernodal_ldlt.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace diaphragm::fem {

namespace {
constexpr int kPanel = 32;  // columns per panel of a front's dense factorisation
}  // namespace

// The symbolic analysis: ordering, elimination tree, supernodes and the fronts' layout (long: one pass whose
// stages share the tree's arrays; split, each stage would take and return all of them).
void SupernodalLdlt::analyze(const SparseMatrix& upper, int relax) {
  if (upper.rows() != upper.cols() || !upper.isCompressed())
    throw std::invalid_argument("SupernodalLdlt: a square, compressed matrix is needed");
  const int n = static_cast<int>(upper.rows());
  n_ = n;
  const int* outer = upper.outerIndexPtr();
  const int* inner = upper.innerIndexPtr();

  // Elimination tree (Liu's algorithm with path compression, Davis 2006 Sec. 4.1): column j's entries above
  // the diagonal are the rows i < j of upper's column j.
  std::vector<int> parent(n, -1), ancestor(n, -1);
  for (int j = 0; j < n; ++j)
    for (int k = outer[j]; k < outer[j + 1]; ++k)
      for (int i = inner[k]; i != -1 && i < j;) {
        const int next = ancestor[i];
        ancestor[i] = j;
        if (next == -1) parent[i] = j;
        i = next;
      }
  // Postorder (depth first, children in ascending order): q_ maps the caller's index to its position.
  std::vector<int> head(n, -1), sibling(n, -1), post;
  post.reserve(n);
  for (int j = n - 1; j >= 0; --j)
    if (parent[j] != -1) sibling[j] = head[parent[j]], head[parent[j]] = j;
  std::vector<int> dfs;
  for (int root = 0; root < n; ++root) {
    if (parent[root] != -1) continue;
    dfs.push_back(root);
    while (!dfs.empty()) {
      const int top = dfs.back();
      if (head[top] != -1) {
        const int c = head[top];
        head[top] = sibling[c];
        dfs.push_back(c);
      } else {
        dfs.pop_back();
        post.push_back(top);
      }
    }
  }
  q_.assign(n, 0);
  for (int k = 0; k < n; ++k) q_[post[k]] = k;
  std::vector<int> par(n, -1);  // the tree in internal numbering
  for (int j = 0; j < n; ++j) par[q_[j]] = parent[j] < 0 ? -1 : q_[parent[j]];

  // The lower triangle of the postordered matrix, by column, and where each entry's value comes from.
  std::vector<int> count(n + 1, 0);
  for (int j = 0; j < n; ++j)
    for (int k = outer[j]; k < outer[j + 1]; ++k) ++count[std::min(q_[inner[k]], q_[j]) + 1];
  col_ptr_.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) col_ptr_[j + 1] = col_ptr_[j] + count[j + 1];
  col_rows_.assign(col_ptr_[n], 0);
  value_from_.assign(col_ptr_[n], 0);
  std::vector<int> fill(col_ptr_.begin(), col_ptr_.end() - 1);
  for (int j = 0; j < n; ++j)
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      const int a = q_[inner[k]], b = q_[j], c = std::min(a, b);
      col_rows_[fill[c]] = std::max(a, b);
      value_from_[fill[c]++] = k;
    }
  {
    std::vector<std::pair<int, int>> tmp;
    for (int c = 0; c < n; ++c) {
      tmp.clear();
      for (int k = col_ptr_[c]; k < col_ptr_[c + 1]; ++k) tmp.emplace_back(col_rows_[k], value_from_[k]);
      std::sort(tmp.begin(), tmp.end());
      for (int k = col_ptr_[c]; k < col_ptr_[c + 1]; ++k)
        col_rows_[k] = tmp[k - col_ptr_[c]].first, value_from_[k] = tmp[k - col_ptr_[c]].second;
    }
  }

  // Column counts of L below the diagonal: row i of L holds the columns on the tree paths from each k < i
  // with a_ik != 0 up to i (the row subtree, Davis 2006 Sec. 4.4).
  std::vector<int> row_ptr(n + 1, 0), row_cols(col_rows_.size());
  for (int i : col_rows_) ++row_ptr[i + 1];
  for (int i = 0; i < n; ++i) row_ptr[i + 1] += row_ptr[i];
  {
    std::vector<int> at(row_ptr.begin(), row_ptr.end() - 1);
    for (int c = 0; c < n; ++c)
      for (int k = col_ptr_[c]; k < col_ptr_[c + 1]; ++k) row_cols[at[col_rows_[k]]++] = c;
  }
  std::vector<int> cc(n, 0), mark(n, -1);
  for (int i = 0; i < n; ++i) {
    mark[i] = i;
    for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k)
      for (int v = row_cols[k]; mark[v] != i; v = par[v]) {
        ++cc[v];
        mark[v] = i;
      }
  }
  // Fundamental supernodes: column j continues j-1's when j is j-1's parent and only child and L's columns
  // nest (count j-1 = count j + 1).
  std::vector<int> children(n, 0);
  for (int j = 0; j < n; ++j)
    if (par[j] >= 0) ++children[par[j]];
  first_.clear();
  for (int j = 0; j < n; ++j)
    if (!(j > 0 && par[j - 1] == j && children[j] == 1 && cc[j - 1] == cc[j] + 1)) first_.push_back(j);
  first_.push_back(n);
  // Relaxed amalgamation: a supernode whose last column's parent starts the next one (its last child in
  // postorder) is merged into it while the merged one stays within `relax` columns.
  if (relax > 0) {
    std::vector<int> merged;
    const int ns0 = static_cast<int>(first_.size()) - 1;
    for (int s = 0; s < ns0;) {
      int e = s;
      while (e + 1 < ns0 && par[first_[e + 1] - 1] == first_[e + 1] && first_[e + 2] - first_[s] <= relax) ++e;
      merged.push_back(first_[s]);
      s = e + 1;
    }
    merged.push_back(n);
    first_ = merged;
  }
  const int ns = static_cast<int>(first_.size()) - 1;
  std::vector<int> sn_of(n);
  for (int s = 0; s < ns; ++s)
    for (int j = first_[s]; j < first_[s + 1]; ++j) sn_of[j] = s;

  // Row structure of each supernode: its columns' rows below it in A and its children's rows below it.
  std::vector<std::vector<int>> rows(ns), kids(ns);
  parent_.assign(ns, -1);
  block_.assign(ns + 1, 0);
  std::fill(mark.begin(), mark.end(), -1);
  max_front_ = 0;
  for (int s = 0; s < ns; ++s) {
    const int f = first_[s], l = first_[s + 1] - 1;
    std::vector<int>& r = rows[s];
    for (int j = f; j <= l; ++j)
      for (int k = col_ptr_[j]; k < col_ptr_[j + 1]; ++k) {
        const int i = col_rows_[k];
        if (i > l && mark[i] != s) mark[i] = s, r.push_back(i);
      }
    for (int c : kids[s])
      for (int i : rows[c])
        if (i > l && mark[i] != s) mark[i] = s, r.push_back(i);
    std::sort(r.begin(), r.end());
    if (!r.empty()) {
      parent_[s] = sn_of[r.front()];
      kids[parent_[s]].push_back(s);
    }
    const long k = l - f + 1, m = k + static_cast<long>(r.size());
    block_[s + 1] = block_[s] + m * k;
    max_front_ = std::max(max_front_, m);
  }
  rows_ptr_.assign(ns + 1, 0);
  for (int s = 0; s < ns; ++s) rows_ptr_[s + 1] = rows_ptr_[s] + static_cast<int>(rows[s].size());
  rows_.clear();
  rows_.reserve(rows_ptr_[ns]);
  for (int s = 0; s < ns; ++s) rows_.insert(rows_.end(), rows[s].begin(), rows[s].end());

  // The update-matrix stack's peak, by replaying the factorisation's pushes and pops.
  long top = 0;
  max_stack_ = 0;
  std::vector<int> sn_stack;
  std::vector<long> at_stack;
  for (int s = 0; s < ns; ++s) {
    while (!sn_stack.empty() && parent_[sn_stack.back()] == s) {
      top = at_stack.back();
      sn_stack.pop_back(), at_stack.pop_back();
    }
    const long r = rows_ptr_[s + 1] - rows_ptr_[s];
    if (r > 0) {
      sn_stack.push_back(s), at_stack.push_back(top);
      top += r * r;
      max_stack_ = std::max(max_stack_, top);
    }
  }
  l_.assign(block_[ns], 0.0);
  front_.assign(max_front_ * max_front_, 0.0);
  x_.assign(max_front_ * kPanel, 0.0);
  stack_.assign(max_stack_, 0.0);
  stack_sn_.reserve(ns);
  stack_at_.reserve(ns);
  pos_.assign(n, -1);
  d_.setZero(n);
  y_.setZero(n);
  t_.setZero(max_front_);
}

bool SupernodalLdlt::factorize(const SparseMatrix& upper) {
  if (upper.rows() != n_ || upper.nonZeros() != static_cast<Eigen::Index>(value_from_.size()))
    throw std::invalid_argument("SupernodalLdlt: the matrix does not have the analysed pattern");
  const double* a = upper.valuePtr();
  const int ns = static_cast<int>(first_.size()) - 1;
  long top = 0;
  stack_sn_.clear();
  stack_at_.clear();
  for (int s = 0; s < ns; ++s) {
    const int f = first_[s], k = first_[s + 1] - f;
    const int* R = rows_.data() + rows_ptr_[s];
    const int r = rows_ptr_[s + 1] - rows_ptr_[s], m = k + r;
    // The frontal matrix (lower triangle): the supernode's columns of A plus its children's updates.
    Eigen::Map<Eigen::MatrixXd> F(front_.data(), m, m);
    F.triangularView<Eigen::Lower>().setZero();
    for (int j = 0; j < k; ++j) pos_[f + j] = j;
    for (int i = 0; i < r; ++i) pos_[R[i]] = k + i;
    for (int j = 0; j < k; ++j)
      for (int q = col_ptr_[f + j]; q < col_ptr_[f + j + 1]; ++q) F(pos_[col_rows_[q]], j) += a[value_from_[q]];
    // Postorder puts the children's update matrices on top of the stack (extend-add).
    while (!stack_sn_.empty() && parent_[stack_sn_.back()] == s) {
      const int c = stack_sn_.back();
      const int* Rc = rows_.data() + rows_ptr_[c];
      const int rc = rows_ptr_[c + 1] - rows_ptr_[c];
      const double* U = stack_.data() + stack_at_.back();
      for (int b = 0; b < rc; ++b) {
        double* Fb = F.col(pos_[Rc[b]]).data();
        const double* Ub = U + static_cast<long>(b) * rc;
        for (int i = b; i < rc; ++i) Fb[pos_[Rc[i]]] += Ub[i];
      }
      top = stack_at_.back();
      stack_sn_.pop_back(), stack_at_.pop_back();
    }
    // Dense LDL^T of the front's first k columns, right-looking in panels of kPanel columns: each panel
    // factorised column by column within itself, the rows below it solved against it (X = F_below L_p^-T,
    // L_below = X D_p^-1), and everything to its lower right updated by one product, F -= X L_below^T; the
    // last panel's update is the Schur complement, the update matrix for the parent.
    for (int j0 = 0; j0 < k; j0 += kPanel) {
      const int j1 = std::min(k, j0 + kPanel), w = j1 - j0, below = m - j1;
      for (int j = j0; j < j1; ++j) {
        const double d = F(j, j);
        if (!(std::abs(d) > 0) || !std::isfinite(d)) return false;
        d_[f + j] = d;
        for (int i = j + 1; i < j1; ++i) F(i, j) /= d;
        for (int c = j + 1; c < j1; ++c) {
          const double v = F(c, j) * d;
          for (int i = c; i < j1; ++i) F(i, c) -= F(i, j) * v;
        }
      }
      if (below == 0) continue;
      auto Fb = F.block(j1, j0, below, w);
      F.block(j0, j0, w, w).transpose().triangularView<Eigen::UnitUpper>().solveInPlace<Eigen::OnTheRight>(Fb);
      Eigen::Map<Eigen::MatrixXd> X(x_.data(), below, w);
      X = Fb;
      for (int j = 0; j < w; ++j) Fb.col(j) /= d_[f + j0 + j];
      F.bottomRightCorner(below, below).triangularView<Eigen::Lower>() -= X * Fb.transpose();
    }
    if (r > 0) {
      Eigen::Map<Eigen::MatrixXd> U(stack_.data() + top, r, r);
      U.triangularView<Eigen::Lower>() = F.bottomRightCorner(r, r);
      stack_sn_.push_back(s), stack_at_.push_back(top);
      top += static_cast<long>(r) * r;
    }
    Eigen::Map<Eigen::MatrixXd>(l_.data() + block_[s], m, k) = F.leftCols(k);
    for (int j = 0; j < k; ++j) pos_[f + j] = -1;
    for (int i = 0; i < r; ++i) pos_[R[i]] = -1;
  }
  return true;
}

void SupernodalLdlt::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  const int ns = static_cast<int>(first_.size()) - 1;
  for (int i = 0; i < n_; ++i) y_[q_[i]] = b[i];
  // L y = b, supernode by supernode.
  for (int s = 0; s < ns; ++s) {
    const int f = first_[s], k = first_[s + 1] - f;
    const int* R = rows_.data() + rows_ptr_[s];
    const int r = rows_ptr_[s + 1] - rows_ptr_[s];
    Eigen::Map<const Eigen::MatrixXd> L(l_.data() + block_[s], k + r, k);
    auto y1 = y_.segment(f, k);
    L.topRows(k).triangularView<Eigen::UnitLower>().solveInPlace(y1);
    if (r > 0) {
      auto t = t_.head(r);
      t.noalias() = L.bottomRows(r) * y1;
      for (int i = 0; i < r; ++i) y_[R[i]] -= t[i];
    }
  }
  y_.array() /= d_.array();
  // L^T x = y, in reverse.
  for (int s = ns - 1; s >= 0; --s) {
    const int f = first_[s], k = first_[s + 1] - f;
    const int* R = rows_.data() + rows_ptr_[s];
    const int r = rows_ptr_[s + 1] - rows_ptr_[s];
    Eigen::Map<const Eigen::MatrixXd> L(l_.data() + block_[s], k + r, k);
    auto y1 = y_.segment(f, k);
    if (r > 0) {
      auto t = t_.head(r);
      for (int i = 0; i < r; ++i) t[i] = y_[R[i]];
      y1.noalias() -= L.bottomRows(r).transpose() * t;
    }
    L.topRows(k).transpose().triangularView<Eigen::UnitUpper>().solveInPlace(y1);
  }
  x.resize(n_);
  for (int i = 0; i < n_; ++i) x[i] = y_[q_[i]];
}

}  // namespace diaphragm::fem
