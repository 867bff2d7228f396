// The complement and the inverse dynamics (method fast, eq. 27, 29) for ChainKernel.
#include "kernel.hpp"
#include "threads.hpp"

#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace noc_kernel {

// Phi_u factored at P_ with the condition checks of noc._linalg.PassiveFactor, and X_ =
// Phi_u^+ Phi_a (formed when read: ensure_x). The 1-norm condition numbers decide as there;
// an O(n^2) upper bound of |A^-1|_1 from the LU (SmallLU::inverse_norm1_bound) proves them
// small in the common case, and the solves then go by the LU (lu_only_): no inverse is
// formed. Where the bound does not prove it, the explicit inverse in inv_ and the exact
// condition number decide.
// - square Phi_u: its LU; cond_1(Phi_u) <= near_, else handed back;
// - redundant rows: the normal equations G = Phi_u^T Phi_u while cond_1(G) < NORMAL_MAX,
//   else Householder QR; then the check that Phi_a lies in the range of Phi_u.
void ChainKernel::factor() {
  lu_only_ = x_lazy_ = false;
  if (blocked()) return block_factor();  // independent loops (blocks.cpp)
  split(P_);
  if (nc_ == nu_) {
    // a zero pivot: the inverse is not finite, as LAPACK's dgetri refuses it
    if (!lu_.compute(Pu_)) throw KernelFallback("Phi_u is near singular");
    const double norm = norm1(Pu_);
    if (norm * lu_.inverse_norm1_bound() <= near_) {  // cond_1 <= the bound's: accepted
      lu_only_ = true;
      x_lazy_ = have_x_ = true;  // X_ solved when it is read (ensure_x)
      return;
    }
    lu_.inverse(inv_);
    if (!(norm * norm1(inv_) <= near_)) throw KernelFallback("Phi_u is near singular");
  } else {
    G_.resize(nu_, nu_);  // a no-op: small_atb's shape
    small_atb(Pu_, Pu_, G_);
    const bool regular = lu_.compute(G_);  // a singular normal matrix takes the QR below
    const double norm = norm1(G_);
    const double bound = regular ? norm * lu_.inverse_norm1_bound()
                                 : std::numeric_limits<double>::infinity();
    if (bound < kNormalMax && std::sqrt(bound) <= near_) {  // so is cond_1(G): normal
      lu_only_ = true;
    } else {
      double cond = std::numeric_limits<double>::infinity();
      if (regular) {
        lu_.inverse(Gi_);
        cond = norm * norm1(Gi_);
      }
      if (cond < kNormalMax) {
        if (!(std::sqrt(cond) <= near_)) throw KernelFallback("Phi_u is near singular");
        inv_.noalias() = Gi_ * Pu_.transpose();
      } else {  // Householder QR, no pivoting: the 1-norm condition number of R
        Eigen::HouseholderQR<MatrixXd> qr(Pu_);
        const MatrixXd R = qr.matrixQR().topRows(nu_).triangularView<Eigen::Upper>();
        const MatrixXd R_inv = R.triangularView<Eigen::Upper>().solve(
            MatrixXd::Identity(nu_, nu_));
        if (!(norm1(R) * norm1(R_inv) <= near_)) throw KernelFallback("Phi_u is near singular");
        const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(nc_, nu_);
        inv_ = R_inv * Q.transpose();
      }
    }
    // Phi_a in the range of Phi_u (sample.rates: the gap of the NOC's consistency); not
    // with redundant actuation, whose given rates are checked instead (hybrid.cpp). X_ is
    // then Phi_u^+ Phi's actuated columns.
    if (!internal_) {
      passive_solve(P_, Mx_);
      Gap_ = P_;
      small_ab<'-'>(Pu_, Mx_, Gap_);
      if (!(Gap_.cwiseAbs().maxCoeff() <= kConsistency))
        throw KernelFallback("the closures constrain the actuated joints here");
      for (Index i = 0; i < na_; ++i) X_.col(i) = Mx_.col(ia_[static_cast<size_t>(i)]);
      have_x_ = true;
      return;
    }
    if (lu_only_) {
      x_lazy_ = have_x_ = true;
      return;
    }
  }
  X_.noalias() = inv_ * Pa_;
  have_x_ = true;
}

// X_ = Phi_u^+ Phi_a by the LU of a factor() that left it unsolved (the inverse dynamics
// of a closed form never reads it); split() calls it before Pa_ changes.
void ChainKernel::ensure_x() {
  if (!x_lazy_) return;
  x_lazy_ = false;
  passive_solve(Pa_, X_);  // lu_only_ holds: by the LU
}

// out (nu, m) = Phi_u^+ B for B (nc, m), a vector (m = 1) or a matrix, after factor(): by
// the LU (of Phi_u, or of the normal matrix G: G^-1 Phi_u^T B) or the left inverse.
template <class Dense>
void ChainKernel::passive_solve(const Dense &B, Dense &out) const {
  if (!lu_only_) {
    out.noalias() = inv_ * B;
  } else {
    if (nc_ == nu_) {
      out = B;
    } else {
      out.resize(nu_, B.cols());
      small_atb(Pu_, B, out);
    }
    lu_.solve_in_place(out);
  }
}
template void ChainKernel::passive_solve<VectorXd>(const VectorXd &, VectorXd &) const;
template void ChainKernel::passive_solve<MatrixXd>(const MatrixXd &, MatrixXd &) const;

// out (nc,) = Phi_u^+T c for c (nu,), after factor() (the closures' multipliers): by the
// LU's transposed solve (Phi_u G^-T c with redundant rows) or the left inverse.
void ChainKernel::passive_solve_transpose(const VectorXd &c, VectorXd &out) {
  if (!lu_only_) {
    out.noalias() = inv_.transpose() * c;
  } else if (nc_ == nu_) {
    out = c;
    lu_.solve_transpose_in_place(out);
  } else {
    ws_ = c;
    lu_.solve_transpose_in_place(ws_);
    out.resize(nc_);
    small_ab(Pu_, ws_, out);
  }
}

// dq = L dqa and ddq = L ddqa + (the drift term) at the factored q_: the kinematics at
// (q_, dq_, [ddqa; 0]) (world_motion from the closure pass, or one forwardKinematics) and the
// closures' acceleration errors there.
void ChainKernel::rates(const CRef &dqa, const CRef &ddqa) {
  dq_.setZero();
  for (Index i = 0; i < na_; ++i) dq_[ia_[static_cast<size_t>(i)]] = dqa[i];
  small_ab(Pa_, dqa, wc_);  // Phi dq over the actuated columns (Pa_ of factor())
  passive_solve(wc_, wu_);
  for (Index j = 0; j < nu_; ++j) dq_[iu_[static_cast<size_t>(j)]] = -wu_[j];
  ddq_.setZero();
  for (Index i = 0; i < na_; ++i) ddq_[ia_[static_cast<size_t>(i)]] = ddqa[i];
  if (world_) {
    world_motion(dq_, ddq_);  // passes.cpp; the points' rows from its world twists
    rows.acceleration(model, data, q_, dq_, ddq_, e_, &ov_, &oa_);
  } else {
    pinocchio::forwardKinematics(model, data, q_, dq_, ddq_);
    rows.acceleration(model, data, q_, dq_, ddq_, e_);
  }
  passive_solve(e_, wu_);
  for (Index j = 0; j < nu_; ++j) ddq_[iu_[static_cast<size_t>(j)]] = -wu_[j];
}

// tau_a = L^T rnea(q, dq, ddq) at the closed q_ (P_ holds Phi there); dq_, ddq_ set.
void ChainKernel::inverse_at(const CRef &dqa, const CRef &ddqa, Eigen::Ref<VectorXd> tau) {
  factor();
  rates(dqa, ddqa);
  const VectorXd &tree =  // method noc (noc_method.cpp) or fast (passes.cpp, or rnea)
      literal_ ? literal_tree()
      : world_ ? world_tree(ddq_)
               : pinocchio::rnea(model, data, q_, dq_, ddq_);
  project(tree, tau);
}

// tau_a = L^T tree = tree_a - Phi_a^T Phi_u^-T tree_u at the factored q_; an overflow of
// tau_a, dq_ or ddq_ is handed back.
void ChainKernel::project(const VectorXd &tree, Eigen::Ref<VectorXd> tau) {
  for (Index j = 0; j < nu_; ++j) wu_[j] = tree[iu_[static_cast<size_t>(j)]];
  passive_solve_transpose(wu_, wc_);  // the multipliers
  for (Index i = 0; i < na_; ++i) tau[i] = tree[ia_[static_cast<size_t>(i)]];
  small_atb<'-'>(Pa_, wc_, tau);
  if (!tau.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw KernelFallback("a result overflows");
}

// One sample at a closed q (nq,): tau_a (na,).
VectorXd ChainKernel::inverse_closed(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa) {
  q_ = q;
  evaluate(q_, r_, P_);
  VectorXd tau(na_);
  inverse_at(dqa, ddqa, tau);
  return tau;
}

// Rows of closed configurations Q (N, nq): tau_a (N, na), on threads_ threads if large
// (threads.hpp). A closed form whose residual exceeds ``accepted`` is handed back.
MatrixXd ChainKernel::inverse_closed_batch(const MatrixXd &Q, const MatrixXd &DQA,
                                           const MatrixXd &DDQA, double accepted) {
  check_batch(*this, Q, model.nq, DQA, DDQA);
  MatrixXd tau(na_, Q.rows());  // a column per sample: the threads write apart
  const MatrixXd Qt = Q.transpose(), Vt = DQA.transpose(), At = DDQA.transpose();
  parallel(*this, Q.rows(), [&](ChainKernel &k, Index s) {
    k.q_ = Qt.col(s);
    k.evaluate(k.q_, k.r_, k.P_);
    if (!(k.r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
    k.inverse_at(Vt.col(s), At.col(s), tau.col(s));
  });
  return tau.transpose();
}

// A motion (N, na) from a closed start q0 (nq,): the first sample by continuation (first)
// or one step, each later one from the previous. Returns tau_a (N, na); last_q() the end.
MatrixXd ChainKernel::inverse_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                        const MatrixXd &DDQA, bool first) {
  MatrixXd tau(na_, QA.rows());
  const MatrixXd Vt = DQA.transpose(), At = DDQA.transpose();
  q_ = q0;
  bool known = false;
  for (Eigen::Index k = 0; k < QA.rows(); ++k) {
    qa_k_ = QA.row(k).transpose();  // kept: no temporary per sample
    follow(qa_k_, first && k == 0, known);
    // P_ is the pass at q_; the forward kinematics of inverse_at leaves oMi at q_ too
    inverse_at(Vt.col(k), At.col(k), tau.col(k));
    known = true;  // P_, X_ (from inverse_at) and sig_ belong to q_
  }
  return tau.transpose();
}

// One sample from a closed start q0 (nq,), by continuation (first) or one step: tau_a (na,).
VectorXd ChainKernel::inverse_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                      const VectorXd &ddqa, bool first) {
  q_ = q0;
  follow(qa, first, false);
  VectorXd tau(na_);
  inverse_at(dqa, ddqa, tau);
  return tau;
}

// One sample at a configuration that should close (a closed form): tau_a (na,), or handed
// back if its residual exceeds ``accepted``.
VectorXd ChainKernel::inverse_closed_checked(const VectorXd &q, const VectorXd &dqa,
                                             const VectorXd &ddqa, double accepted) {
  q_ = q;
  evaluate(q_, r_, P_);
  if (!(r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
  VectorXd tau(na_);
  inverse_at(dqa, ddqa, tau);
  return tau;
}

}  // namespace noc_kernel
