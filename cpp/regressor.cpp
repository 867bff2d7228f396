// The identification regressor for ChainKernel: Y_a = L^T Y_tree (eq. 27, 29), Y_tree from
// Pinocchio's computeJointTorqueRegressor at the completed state of each sample.
#include "kernel.hpp"
#include "threads.hpp"

#include <pinocchio/algorithm/regressor.hpp>

namespace noc_kernel {

// Y_a (na, 10 n_bodies) at the closed q_ (P_ holds Phi there): dq_, ddq_ completed first.
// Y_a = Y_tree[a] - Phi_a^T Phi_u^-T Y_tree[u], as tau_a in inverse_at.
void ChainKernel::regressor_at(const VectorXd &dqa, const VectorXd &ddqa,
                               Eigen::Ref<MatrixXd> Y) {
  factor();
  rates(dqa, ddqa);
  const MatrixXd &tree = pinocchio::computeJointTorqueRegressor(model, data, q_, dq_, ddq_);
  Yu_.resize(nu_, tree.cols());
  for (Index j = 0; j < nu_; ++j) Yu_.row(j) = tree.row(iu_[static_cast<size_t>(j)]);
  for (Index i = 0; i < na_; ++i) Y.row(i) = tree.row(ia_[static_cast<size_t>(i)]);
  Y.noalias() -= Pa_.transpose() * (inv_.transpose() * Yu_);
  if (!Y.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw KernelFallback("a result overflows");
}

// Rows of closed configurations Q (N, nq): the samples' Y_a stacked, (N na, p), on threads_
// threads if large (threads.hpp).
MatrixXd ChainKernel::regressor_closed_batch(const MatrixXd &Q, const MatrixXd &DQA,
                                             const MatrixXd &DDQA, double accepted) {
  MatrixXd Y(Q.rows() * na_, 10 * (model.njoints - 1));
  parallel(*this, Q.rows(), [&](ChainKernel &k, Index s) {
    k.q_ = Q.row(s).transpose();
    k.evaluate(k.q_, k.r_, k.P_);
    if (!(k.r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
    k.regressor_at(DQA.row(s).transpose(), DDQA.row(s).transpose(),
                   Y.middleRows(s * na_, na_));
  });
  return Y;
}

// A motion (N, na) from a closed start q0 (nq,), completed as inverse_motion: (N na, p).
MatrixXd ChainKernel::regressor_motion(const VectorXd &q0, const MatrixXd &QA,
                                       const MatrixXd &DQA, const MatrixXd &DDQA,
                                       bool first) {
  MatrixXd Y(QA.rows() * na_, 10 * (model.njoints - 1));
  q_ = q0;
  bool known = false;
  for (Index k = 0; k < QA.rows(); ++k) {
    follow(QA.row(k).transpose(), first && k == 0, known);
    regressor_at(DQA.row(k).transpose(), DDQA.row(k).transpose(), Y.middleRows(k * na_, na_));
    known = true;  // P_, X_ (from factor) and sig_ belong to q_
  }
  return Y;
}

}  // namespace noc_kernel
