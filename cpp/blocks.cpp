// Phi_u by blocks (see ChainKernel::Block in kernel.hpp): the loops of a chain that share no
// passive joint are factored apart. Each routine is its dense twin in inverse.cpp or
// completion.cpp applied to every block, with the same checks on the whole matrix: the
// 1-norm of a block-diagonal matrix (its largest column sum) is the largest of its blocks'.
#include "kernel.hpp"

#include <numeric>

namespace noc_kernel {

namespace {
// Union-find over the passive positions 0..nu-1.
Index root(std::vector<Index> &parent, Index i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// The velocity columns of joint j's support (every joint from the root to j).
void support_columns(const Model &model, pinocchio::JointIndex j, std::vector<Index> &out) {
  for (const auto k : model.supports[j]) {
    if (k == 0) continue;
    const auto &jm = model.joints[k];
    for (int c = 0; c < jm.nv(); ++c) out.push_back(jm.idx_v() + c);
  }
}
}  // namespace

void ChainKernel::setup_blocks() {
  // each closure: its first row, its number of rows, the columns its rows can touch
  struct Group {
    Index row, size;
    std::vector<Index> cols;
  };
  std::vector<Group> groups;
  for (size_t i = 0; i < rows.points.size(); ++i)
    groups.push_back({rows.point_rows[i], 3, rows.point_cols[i].cols});
  for (size_t i = 0; i < rows.welds.size(); ++i)
    groups.push_back({rows.weld_rows[i], 6, rows.weld_cols[i].cols});
  for (const auto &k : rows.kinds) {
    Group g{k.row, k.distance ? 1 : k.T.rows() + k.N.rows(), {}};
    support_columns(model, k.j1, g.cols);
    support_columns(model, k.j2, g.cols);
    groups.push_back(g);
  }
  for (const auto &c : rows.couplings) {
    Group g{c.row, 1, {c.iv1}};
    if (c.iv2 >= 0) g.cols.push_back(c.iv2);
    groups.push_back(g);
  }
  std::vector<Index> position(static_cast<size_t>(nv_), -1);
  for (Index j = 0; j < nu_; ++j) position[static_cast<size_t>(iu_[static_cast<size_t>(j)])] = j;
  std::vector<Index> parent(static_cast<size_t>(nu_));
  std::iota(parent.begin(), parent.end(), Index(0));
  std::vector<Index> first(groups.size(), -1);  // a passive position of each group, or -1
  for (size_t g = 0; g < groups.size(); ++g)
    for (const Index c : groups[g].cols) {
      const Index p = position[static_cast<size_t>(c)];
      if (p < 0) continue;
      if (first[g] < 0) first[g] = p;
      parent[static_cast<size_t>(root(parent, p))] = root(parent, first[g]);
    }
  // one block per component (columns in iu_ order), then one per group without a passive
  // column (rows that must vanish: the consistency check reads them)
  std::vector<Index> block_of(static_cast<size_t>(nu_), -1);
  for (Index j = 0; j < nu_; ++j) {
    const Index r = root(parent, j);
    if (block_of[static_cast<size_t>(r)] < 0) {
      block_of[static_cast<size_t>(r)] = static_cast<Index>(blocks_.size());
      blocks_.emplace_back();
    }
    blocks_[static_cast<size_t>(block_of[static_cast<size_t>(r)])].cols.push_back(j);
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    Block *b;
    if (first[g] < 0) {
      blocks_.emplace_back();
      b = &blocks_.back();
    } else {
      b = &blocks_[static_cast<size_t>(block_of[static_cast<size_t>(root(parent, first[g]))])];
    }
    for (Index k = 0; k < groups[g].size; ++k) b->rows.push_back(groups[g].row + k);
  }
  for (auto &b : blocks_) std::sort(b.rows.begin(), b.rows.end());
}

void ChainKernel::gather_block(Block &b) {
  const Index m = static_cast<Index>(b.rows.size()), n = static_cast<Index>(b.cols.size());
  b.Pu.resize(m, n);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i)
      b.Pu(i, j) = Pu_(b.rows[static_cast<size_t>(i)], b.cols[static_cast<size_t>(j)]);
}

// factor() by blocks: inv_ block by block (zero elsewhere), the condition checks of the
// whole Phi_u, the consistency of Phi_a with the range of Phi_u, and X_ = inv_ Phi_a.
void ChainKernel::block_factor() {
  split(P_);
  inv_.setZero();
  X_.setZero();
  const bool square = nc_ == nu_;
  double n1 = 0.0, n2 = 0.0;  // the largest 1-norms of the blocks and of their inverses
  bool normal = true;         // the normal equations serve every block (redundant rows)
  for (auto &b : blocks_) {
    if (b.cols.empty()) {
      if (square) throw KernelFallback("Phi_u is near singular");
      continue;
    }
    if (b.rows.size() < b.cols.size() || (square && b.rows.size() != b.cols.size()))
      throw KernelFallback("Phi_u is near singular");
    gather_block(b);
    if (square) {
      if (!b.lu.compute(b.Pu)) throw KernelFallback("Phi_u is near singular");  // a zero pivot
      b.lu.inverse(b.inv);
      n1 = std::max(n1, norm1(b.Pu));
      n2 = std::max(n2, norm1(b.inv));
    } else {
      b.G.noalias() = b.Pu.transpose() * b.Pu;
      n1 = std::max(n1, norm1(b.G));
      if (b.lu.compute(b.G)) {
        b.lu.inverse(b.inv);  // G^-1 for now
        n2 = std::max(n2, norm1(b.inv));
      } else {  // a singular normal matrix: the QR below
        n2 = std::numeric_limits<double>::infinity();
      }
    }
  }
  if (square) {
    if (!(n1 * n2 <= near_)) throw KernelFallback("Phi_u is near singular");
  } else {
    const double cond = n1 * n2;
    normal = cond < kNormalMax;
    if (normal && !(std::sqrt(cond) <= near_)) throw KernelFallback("Phi_u is near singular");
    if (normal) {
      for (auto &b : blocks_)
        if (!b.cols.empty()) b.inv = (b.inv * b.Pu.transpose()).eval();
    } else {  // Householder QR of each block, no pivoting: R's 1-norm condition number
      double r1 = 0.0, r2 = 0.0;
      for (auto &b : blocks_) {
        if (b.cols.empty()) continue;
        const Index n = static_cast<Index>(b.cols.size()), m = static_cast<Index>(b.rows.size());
        Eigen::HouseholderQR<MatrixXd> qr(b.Pu);
        const MatrixXd R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
        const MatrixXd R_inv = R.triangularView<Eigen::Upper>().solve(MatrixXd::Identity(n, n));
        r1 = std::max(r1, norm1(R));
        r2 = std::max(r2, norm1(R_inv));
        const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(m, n);
        b.inv = R_inv * Q.transpose();
      }
      if (!(r1 * r2 <= near_)) throw KernelFallback("Phi_u is near singular");
    }
  }
  double gap = 0.0;  // Phi - Phi_u inv_ Phi, block by block (redundant rows only)
  for (auto &b : blocks_) {
    const Index m = static_cast<Index>(b.rows.size());
    b.Pb.resize(m, nv_);  // the block's work arrays: sized once, no allocation per sample
    b.Ab.resize(m, na_);
    for (Index i = 0; i < m; ++i) {
      b.Pb.row(i) = P_.row(b.rows[static_cast<size_t>(i)]);
      b.Ab.row(i) = Pa_.row(b.rows[static_cast<size_t>(i)]);
    }
    if (b.cols.empty()) {
      gap = std::max(gap, b.Pb.cwiseAbs().maxCoeff());
      continue;
    }
    for (Index j = 0; j < static_cast<Index>(b.cols.size()); ++j)
      for (Index i = 0; i < m; ++i)
        inv_(b.cols[static_cast<size_t>(j)], b.rows[static_cast<size_t>(i)]) = b.inv(j, i);
    b.Xb.noalias() = b.inv * b.Ab;
    for (Index j = 0; j < static_cast<Index>(b.cols.size()); ++j)
      X_.row(b.cols[static_cast<size_t>(j)]) = b.Xb.row(j);
    if (!square) gap = std::max(gap, (b.Pb - b.Pu * (b.inv * b.Pb)).cwiseAbs().maxCoeff());
  }
  if (!square && !internal_ && !(gap <= kConsistency))
    throw KernelFallback("the closures constrain the actuated joints here");
  have_x_ = true;
}

// tangent() by blocks: X_ = Phi_u^-1 Phi_a (normal equations with redundant rows); false
// where a block is singular.
bool ChainKernel::block_tangent() {
  X_.setZero();
  for (auto &b : blocks_) {
    if (b.cols.empty()) {
      if (nc_ == nu_) return false;
      continue;
    }
    const Index m = static_cast<Index>(b.rows.size());
    if (m < static_cast<Index>(b.cols.size()) ||
        (nc_ == nu_ && m != static_cast<Index>(b.cols.size())))
      return false;
    gather_block(b);
    b.Ab.resize(m, na_);
    for (Index i = 0; i < m; ++i) b.Ab.row(i) = Pa_.row(b.rows[static_cast<size_t>(i)]);
    if (nc_ == nu_) {  // singular: a zero pivot, as tangent()
      if (!b.lu.compute(b.Pu)) return false;
      b.Xb = b.Ab;
    } else {
      b.G.noalias() = b.Pu.transpose() * b.Pu;
      if (!b.lu.compute(b.G)) return false;
      b.Xb.noalias() = b.Pu.transpose() * b.Ab;
    }
    b.lu.solve_in_place(b.Xb);
    for (Index j = 0; j < static_cast<Index>(b.cols.size()); ++j)
      X_.row(b.cols[static_cast<size_t>(j)]) = b.Xb.row(j);
  }
  return X_.allFinite();
}

// step_into()'s x (nu,): Phi_u x = r_ block by block (its normal equations with redundant
// rows); a block that cannot give it hands the step back, as a singular LU would.
void ChainKernel::block_step(VectorXd &x) {
  x.setZero(nu_);
  for (auto &b : blocks_) {
    const Index m = static_cast<Index>(b.rows.size()), n = static_cast<Index>(b.cols.size());
    if (n == 0) {
      if (nc_ == nu_) throw KernelFallback("a Newton step the LU solve cannot give");
      continue;
    }
    if (m < n || (nc_ == nu_ && m != n))
      throw KernelFallback("a Newton step the LU solve cannot give");
    gather_block(b);
    b.rb.resize(m);
    for (Index i = 0; i < m; ++i) b.rb[i] = r_[b.rows[static_cast<size_t>(i)]];
    bool ok;
    if (nc_ == nu_) {
      ok = b.lu.compute(b.Pu);
      b.xb = b.rb;
    } else {
      b.G.noalias() = b.Pu.transpose() * b.Pu;
      ok = b.lu.compute(b.G);
      b.xb.noalias() = b.Pu.transpose() * b.rb;
    }
    if (!ok) throw KernelFallback("a Newton step the LU solve cannot give");  // a zero pivot
    b.lu.solve_in_place(b.xb);
    for (Index j = 0; j < n; ++j) x[b.cols[static_cast<size_t>(j)]] = b.xb[j];
  }
}

// The sign of det of the mode block (signature()) as the product of the blocks' signs: the
// mode rows of each block against its columns (a block with as many mode rows as columns;
// else the determinant vanishes). The permutation that orders the blocks changes the sign
// by a constant, which the tracking's comparisons of one kernel's signs do not see.
int ChainKernel::block_signature(const MatrixXd &P) {
  std::vector<Index> block_of_row(static_cast<size_t>(nc_), -1);
  for (size_t k = 0; k < blocks_.size(); ++k)
    for (const Index r : blocks_[k].rows)
      block_of_row[static_cast<size_t>(r)] = static_cast<Index>(k);
  int sign = 1;
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const auto &b = blocks_[k];
    std::vector<Index> mine;
    for (const Index r : mode_rows_)
      if (block_of_row[static_cast<size_t>(r)] == static_cast<Index>(k)) mine.push_back(r);
    if (mine.size() != b.cols.size()) return 0;
    if (mine.empty()) continue;
    const Index n = static_cast<Index>(mine.size());
    MatrixXd B(n, n);
    for (Index j = 0; j < n; ++j) {
      const Index col = iu_[static_cast<size_t>(b.cols[static_cast<size_t>(j)])];
      for (Index i = 0; i < n; ++i) B(i, j) = P(mine[static_cast<size_t>(i)], col);
    }
    SmallLU lu;
    lu.compute(B);
    const double d = lu.determinant();  // 0 where singular
    if (!std::isfinite(d) || d == 0.0) return 0;
    if (d < 0.0) sign = -sign;
  }
  return sign;
}

}  // namespace noc_kernel
