// The complement and the inverse dynamics (method fast, eq. 27, 29) for ChainKernel.
#include "kernel.hpp"
#include "threads.hpp"

#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace noc_kernel {

// inv_ (nu, nc): the explicit inverse of Phi_u at P_ with its exact 1-norm condition number;
// with redundant rows, of the normal equations while well conditioned, else by QR
// (noc._linalg.PassiveFactor), and the check that Phi_a lies in the range of Phi_u. X_ set.
void ChainKernel::factor() {
  if (blocked()) return block_factor();  // independent loops (blocks.cpp)
  split(P_);
  if (nc_ == nu_) {
    // a zero pivot: the inverse is not finite, as LAPACK's dgetri refuses it
    if (!lu_.compute(Pu_)) throw KernelFallback("Phi_u is near singular");
    lu_.inverse(inv_);
    if (!(norm1(Pu_) * norm1(inv_) <= near_)) throw KernelFallback("Phi_u is near singular");
  } else {
    G_.noalias() = Pu_.transpose() * Pu_;
    double cond = std::numeric_limits<double>::infinity();  // a singular normal matrix takes the QR below
    if (lu_.compute(G_)) {
      lu_.inverse(Gi_);
      cond = norm1(G_) * norm1(Gi_);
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
    // Phi_a in the range of Phi_u (sample.rates: the gap of the NOC's consistency); not
    // with redundant actuation, whose given rates are checked instead (hybrid.cpp)
    if (!internal_) {
      Mx_.noalias() = inv_ * P_;
      Gap_ = P_;
      Gap_.noalias() -= Pu_ * Mx_;
      if (!(Gap_.cwiseAbs().maxCoeff() <= kConsistency))
        throw KernelFallback("the closures constrain the actuated joints here");
    }
  }
  X_.noalias() = inv_ * Pa_;
  have_x_ = true;
}

// dq = L dqa and ddq = L ddqa + (the drift term) at the factored q_: the kinematics at
// (q_, dq_, [ddqa; 0]) (world_motion from the closure pass, or one forwardKinematics) and the
// closures' acceleration errors there.
void ChainKernel::rates(const CRef &dqa, const CRef &ddqa) {
  dq_.setZero();
  for (Index i = 0; i < na_; ++i) dq_[ia_[static_cast<size_t>(i)]] = dqa[i];
  wc_.noalias() = P_ * dq_;
  wu_.noalias() = inv_ * wc_;
  for (Index j = 0; j < nu_; ++j) dq_[iu_[static_cast<size_t>(j)]] = -wu_[j];
  ddq_.setZero();
  for (Index i = 0; i < na_; ++i) ddq_[ia_[static_cast<size_t>(i)]] = ddqa[i];
  if (world_)
    world_motion(dq_, ddq_);  // passes.cpp
  else
    pinocchio::forwardKinematics(model, data, q_, dq_, ddq_);
  rows.acceleration(model, data, q_, dq_, ddq_, e_);
  wu_.noalias() = inv_ * e_;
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
  wc_.noalias() = inv_.transpose() * wu_;  // the multipliers
  for (Index i = 0; i < na_; ++i) tau[i] = tree[ia_[static_cast<size_t>(i)]];
  tau.noalias() -= Pa_.transpose() * wc_;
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
    follow(QA.row(k).transpose(), first && k == 0, known);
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
