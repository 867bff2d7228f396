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
  if (world_) return regressor_world(YT);
  const MatrixXd &tree = pinocchio::computeJointTorqueRegressor(model, data, q_, dq_, ddq_);
  Yu_.resize(nu_, tree.cols());
  for (Index j = 0; j < nu_; ++j) Yu_.row(j) = tree.row(iu_[static_cast<size_t>(j)]);
  for (Index i = 0; i < na_; ++i) YT.col(i) = tree.row(ia_[static_cast<size_t>(i)]).transpose();
  ensure_x();
  YT.noalias() -= Yu_.transpose() * X_;  // X_ = Phi_u^-1 Phi_a, from factor()
  if (!YT.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw KernelFallback("a result overflows");
}

// regressor_at by the world pass (where world_; after rates(), which left ov_ and inc_ at
// (q_, dq_)): the bodies' accelerations oa_ with the whole ddq_ (world_tree's first sweep),
// then body by body Y_a's block of its 10 parameters (Pinocchio's toDynamicParameters, in
// the body's frame) as T_b^T W_b: T_b (6, na) = sum over the joints j that support body b of
// J_j L_j (the body's twists at the origin of {0} per unit dqa, the complement applied), and
// W_b (6, 10) = oMi . bodyRegressor(v_b, a_b - g) (the body's wrench per unit parameter,
// taken to {0}), v_b, a_b its local twist and acceleration. The same numbers as
// L^T computeJointTorqueRegressor (to rounding; tests/noc/kernel/test_kernel_passes.py).
void ChainKernel::regressor_world(Eigen::Ref<MatrixXd> YT) {
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  ensure_x();
  for (int i = 1; i < model.njoints; ++i) {  // oa_ with the whole ddq_
    const auto p = static_cast<Index>(model.parents[static_cast<size_t>(i)]);
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    Vector6d a = oa_.col(p) + inc_.col(i);
    for (int c = iv; c < iv + n; ++c) a += data.J.col(c) * ddq_[c];
    oa_.col(i) = a;
  }
  // L's row of velocity index c: e_i on the actuated ones, -X_ on the passive ones
  Lrow_.resize(nv_, na_);
  Lrow_.setZero();
  for (Index i = 0; i < na_; ++i) Lrow_(ia_[static_cast<size_t>(i)], i) = 1.0;
  for (Index j = 0; j < nu_; ++j) Lrow_.row(iu_[static_cast<size_t>(j)]) = -X_.row(j);
  Tb_.resize(6, na_);
  const pinocchio::Motion &g = model.gravity;
  for (int b = 1; b < model.njoints; ++b) {
    Tb_.setZero();
    for (const pinocchio::JointIndex j : model.supports[static_cast<size_t>(b)]) {
      if (j == 0) continue;
      const int iv = model.idx_vs[j], n = model.nvs[j];
      for (int c = iv; c < iv + n; ++c)
        for (Index a = 0; a < na_; ++a) Tb_.col(a) += data.J.col(c) * Lrow_(c, a);
    }
    const SE3 &oMi = data.oMi[static_cast<size_t>(b)];
    const pinocchio::Motion v = oMi.actInv(pinocchio::Motion(Vector6d(ov_.col(b))));
    const pinocchio::Motion a = oMi.actInv(pinocchio::Motion(Vector6d(oa_.col(b))) - g);
    const Eigen::Matrix<double, 6, 10> local = pinocchio::bodyRegressor(v, a);
    Eigen::Matrix<double, 6, 10> W;
    const Eigen::Matrix3d &R = oMi.rotation();
    const Eigen::Vector3d &t = oMi.translation();
    for (int k = 0; k < 10; ++k) {  // oMi.act of each column's wrench [f; n]
      const Eigen::Vector3d f = R * local.col(k).head<3>();
      W.col(k).head<3>() = f;
      W.col(k).tail<3>() = R * local.col(k).tail<3>() + t.cross(f);
    }
    YT.middleRows<10>(10 * (b - 1)).noalias() = W.transpose() * Tb_;
  }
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
