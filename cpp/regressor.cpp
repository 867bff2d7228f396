// The identification regressor for ChainKernel: Y_a = L^T Y_tree (eq. 27, 29), Y_tree from
// Pinocchio's computeJointTorqueRegressor at the completed state of each sample.
#include "kernel.hpp"
#include "threads.hpp"

#include <pinocchio/algorithm/regressor.hpp>

namespace noc_kernel {

// Y_a^T (10 n_bodies, na) into YT at the closed q_ (P_ holds Phi there): dq_, ddq_ completed
// first. Y_a = Y_tree[a] - Phi_a^T Phi_u^-T Y_tree[u] = Y_tree[a] - X^T Y_tree[u], as tau_a in
// inverse_at. Transposed so that each sample writes contiguous columns of the batch.
void ChainKernel::regressor_at(const VectorXd &dqa, const VectorXd &ddqa,
                               Eigen::Ref<MatrixXd> YT) {
  factor();
  rates(dqa, ddqa);
  const MatrixXd &tree = pinocchio::computeJointTorqueRegressor(model, data, q_, dq_, ddq_);
  Yu_.resize(nu_, tree.cols());
  for (Index j = 0; j < nu_; ++j) Yu_.row(j) = tree.row(iu_[static_cast<size_t>(j)]);
  for (Index i = 0; i < na_; ++i) YT.col(i) = tree.row(ia_[static_cast<size_t>(i)]).transpose();
  ensure_x();
  YT.noalias() -= Yu_.transpose() * X_;  // X_ = Phi_u^-1 Phi_a, from factor()
  if (!YT.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw KernelFallback("a result overflows");
}

// Rows of closed configurations Q (N, nq): the samples' Y_a^T side by side, (p, N na), on
// threads_ threads if large (threads.hpp).
MatrixXd ChainKernel::regressor_closed_batch(const MatrixXd &Q, const MatrixXd &DQA,
                                             const MatrixXd &DDQA, double accepted) {
  check_batch(*this, Q, model.nq, DQA, DDQA);
  MatrixXd Y(10 * (model.njoints - 1), Q.rows() * na_);
  parallel(*this, Q.rows(), [&](ChainKernel &k, Index s) {
    k.q_ = Q.row(s).transpose();
    k.evaluate(k.q_, k.r_, k.P_);
    if (!(k.r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
    k.regressor_at(DQA.row(s).transpose(), DDQA.row(s).transpose(),
                   Y.middleCols(s * na_, na_));
  });
  return Y;
}

// A motion (N, na) from a closed start q0 (nq,), completed as inverse_motion: (p, N na).
MatrixXd ChainKernel::regressor_motion(const VectorXd &q0, const MatrixXd &QA,
                                       const MatrixXd &DQA, const MatrixXd &DDQA,
                                       bool first) {
  check_batch(*this, QA, na_, DQA, DDQA);
  if (q0.size() != model.nq) throw std::invalid_argument("the start q0 is not of size nq");
  MatrixXd Y(10 * (model.njoints - 1), QA.rows() * na_);
  q_ = q0;
  bool known = false;
  for (Index k = 0; k < QA.rows(); ++k) {
    qa_k_ = QA.row(k).transpose();  // kept: no temporary per sample
    follow(qa_k_, first && k == 0, known);
    regressor_at(DQA.row(k).transpose(), DDQA.row(k).transpose(), Y.middleCols(k * na_, na_));
    known = true;  // P_, X_ (from factor) and sig_ belong to q_
  }
  return Y;
}

}  // namespace noc_kernel
