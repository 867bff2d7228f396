// Forward dynamics (eq. 33 solved for ddqa) and the joint-space model (eq. 32-33) for
// ChainKernel, with the same definitions as the Python path (noc.sample.forces, .bodies):
//   fast forward: I = L^T M L (crba, armature included), b = L^T rnea(q, dq, [0; ddq_u]),
//                 I ddqa = tau_a - b by Cholesky;
//   joint space:  I = L^T M L, C = L^T (M L_dot + C_tree L), tau_g = -L^T g, with M the
//                 bodies' mass matrix (crba less the armature: the Python path sums the bodies'
//                 T^T M T, which has none) and C_tree Pinocchio's Coriolis matrix (equal to the
//                 bodies' T^T Omega M T + T^T M K_dot L); noc forward: I ddqa = tau_a - C dqa +
//                 tau_g.
// Whatever the Python path would refuse or warn about (a near-singular Phi_u, an I that is not
// positive definite, an overflow) is handed back (KernelFallback) by the checks of factor() and
// the ones below.
#include "kernel.hpp"
#include "threads.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace noc_kernel {

namespace {

// Columns of the world Jacobian of joint j's support: from its last velocity index up the
// tree (Pinocchio's own walk in getJointJacobian); none for the universe.
template <class F>
void for_support(const Model &model, const Data &data, pinocchio::JointIndex j, F &&f) {
  if (j == 0) return;
  const auto &joint = model.joints[j];
  for (int c = joint.idx_v() + joint.nv() - 1; c >= 0;
       c = data.parents_fromRow[static_cast<size_t>(c)])
    f(static_cast<Index>(c));
}

}  // namespace

// d/dt of the LOCAL_WORLD_ALIGNED Jacobian at the world point p moving with joint j's body
// (rows [linear; angular], sign s), added into D (6, nv); data.J, data.dJ (world) and data.ov
// are those of computeJointJacobiansTimeVariation. v_p = v_o - p x w, so
// d/dt J_p = dJ_lin - p x dJ_ang - p_dot x J_ang with p_dot the point's own velocity.
void add_point_rate(const Model &model, const Data &data, pinocchio::JointIndex j,
                    const Eigen::Vector3d &p, double s, Eigen::Ref<MatrixXd> D) {
  if (j == 0) return;
  const pinocchio::Motion &v = data.ov[j];
  const Eigen::Vector3d p_dot = v.linear() + v.angular().cross(p);
  for_support(model, data, j, [&](Index c) {
    const Eigen::Vector3d w = data.J.col(c).tail<3>();
    const Eigen::Vector3d dw = data.dJ.col(c).tail<3>();
    const Eigen::Vector3d dv = data.dJ.col(c).head<3>();
    D.col(c).head<3>() += s * (dv - p.cross(dw) - p_dot.cross(w));
    D.col(c).tail<3>() += s * dw;
  });
}

Index ChainKernel::dynamics_width(int op) const {
  if (op == kForwardFast || op == kForwardNoc) return na_;
  if (op == kJointSpace) return 2 * na_ * na_ + na_ + model.nq + nv_;
  throw std::invalid_argument("unknown dynamics operation");
}

// L_ (nv, na) from X_: the identity on the actuated rows, -X on the passive ones (eq. 11).
void ChainKernel::complement() {
  ensure_x();
  L_.setZero(nv_, na_);
  for (Index i = 0; i < na_; ++i) L_(ia_[static_cast<size_t>(i)], i) = 1.0;
  for (Index j = 0; j < nu_; ++j) L_.row(iu_[static_cast<size_t>(j)]) = -X_.row(j);
}

// M_ (nv, nv) = crba(q_), both triangles (Pinocchio fills the upper one only).
void ChainKernel::mass() {
  M_ = pinocchio::crba(model, data, q_);
  M_.triangularView<Eigen::StrictlyLower>() = M_.transpose();
}

// I_ = L^T M_ L symmetrised (as the Python path), the Cholesky factor of it in llt_.
void ChainKernel::inertia_of_mass() {
  ML_.noalias() = M_ * L_;
  I_.noalias() = L_.transpose() * ML_;
  I_ = 0.5 * (I_ + I_.transpose()).eval();
}

// ddqa (na,) with I_ ddqa = rhs by Cholesky; an I_ that is not positive definite is handed
// back (the Python path raises SingularConfiguration with its condition number).
void ChainKernel::solve_inertia(const VectorXd &rhs, Eigen::Ref<VectorXd> out) {
  if (!rhs.allFinite()) throw KernelFallback("a result overflows");
  llt_.compute(I_);
  if (llt_.info() != Eigen::Success) throw KernelFallback("I is not positive definite");
  out = llt_.solve(rhs);
  if (!out.allFinite()) throw KernelFallback("a result overflows");
}

// The joint-space model at the factored q_ from dqa: I_, C_, g_ and dq_ (eq. 32-33).
void ChainKernel::joint_space_at(const CRef &dqa) {
  dq_.setZero();
  for (Index i = 0; i < na_; ++i) dq_[ia_[static_cast<size_t>(i)]] = dqa[i];
  wc_.noalias() = P_ * dq_;
  passive_solve(wc_, wu_);
  for (Index j = 0; j < nu_; ++j) dq_[iu_[static_cast<size_t>(j)]] = -wu_[j];
  complement();
  // L_dot: passive rows Y with Phi_u Y = -Phi_dot L in the local rows of P_: a point's or a
  // weld's the public rows' Phi_dot L turned by -R1^T per 3-row block (Phi L = 0 makes the
  // rotation's rate vanish), the other kinds' and the couplings' by rows.rates_kinds
  if (world_)
    world_rates(dq_);  // data.ov, data.dJ from the closure pass (passes.cpp)
  else
    pinocchio::computeJointJacobiansTimeVariation(model, data, q_, dq_);
  D_.resize(6, nv_);
  W_.resize(nc_, na_);
  auto rate = [&](pinocchio::JointIndex j1, const SE3 &M1, pinocchio::JointIndex j2,
                  const SE3 &M2, Index row, Index size) {
    const SE3 c1 = data.oMi[j1] * M1, c2 = data.oMi[j2] * M2;
    D_.setZero();
    add_point_rate(model, data, j1, c1.translation(), 1.0, D_);
    add_point_rate(model, data, j2, c2.translation(), -1.0, D_);
    DL_.noalias() = D_.topRows(size) * L_;
    for (Index b = 0; b < size; b += 3)
      W_.middleRows(row + b, 3).noalias() = -c1.rotation().transpose() * DL_.middleRows(b, 3);
  };
  for (size_t i = 0; i < rows.points.size(); ++i) {
    const auto &m = rows.points[i];
    rate(m.joint1_id, m.joint1_placement, m.joint2_id, m.joint2_placement,
         rows.point_rows[i], 3);
  }
  for (size_t i = 0; i < rows.welds.size(); ++i) {
    const auto &m = rows.welds[i];
    rate(m.joint1_id, m.joint1_placement, m.joint2_id, m.joint2_placement,
         rows.weld_rows[i], 6);
  }
  rows.rates_kinds(model, data, q_, dq_, L_, W_);  // the other kinds and the couplings
  Ld_.setZero(nv_, na_);
  passive_solve(W_, Yw_);
  for (Index j = 0; j < nu_; ++j) Ld_.row(iu_[static_cast<size_t>(j)]) = -Yw_.row(j);
  if (world_) {
    joint_space_bodies();  // eq. 32 body by body (passes.cpp)
  } else {
    mass();
    M_.diagonal() -= model.armature;  // the bodies' mass matrix (see the file's notes)
    inertia_of_mass();
    const MatrixXd &Ct = pinocchio::computeCoriolisMatrix(model, data, q_, dq_);
    C_.noalias() = L_.transpose() * (M_ * Ld_ + Ct * L_);
    const VectorXd &g = pinocchio::computeGeneralizedGravity(model, data, q_);
    g_.noalias() = -(L_.transpose() * g);
  }
  if (!I_.allFinite() || !C_.allFinite() || !g_.allFinite() || !dq_.allFinite())
    throw KernelFallback("a result overflows");
}

// One sample at the closed q_ (P_ holds Phi there): the row of operation op into out.
void ChainKernel::dynamics_at(int op, const CRef &dqa, const CRef &tau,
                              Eigen::Ref<VectorXd> out) {
  if (op == kForwardFast) {
    zero_.setZero(na_);
    bias_.resize(na_);
    inverse_at(dqa, zero_, bias_);  // factor(), the bias at ddqa = 0
    mass();
    complement();
    inertia_of_mass();
    solve_inertia(tau - bias_, out);
    return;
  }
  factor();
  joint_space_at(dqa);
  if (op == kForwardNoc) {
    solve_inertia(tau - (C_ * dqa - g_), out);
    return;
  }
  const Index n2 = na_ * na_;
  for (Index i = 0; i < na_; ++i) {  // row-major I and C
    out.segment(i * na_, na_) = I_.row(i).transpose();
    out.segment(n2 + i * na_, na_) = C_.row(i).transpose();
  }
  out.segment(2 * n2, na_) = g_;
  out.segment(2 * n2 + na_, model.nq) = q_;
  out.segment(2 * n2 + na_ + model.nq, nv_) = dq_;
}

// The sizes at the boundary: a wrong one would read out of bounds (Python validates them
// before; this guards the kernel's own callers).
void ChainKernel::check_sizes(int op, Index n, Index rows_dqa, Index cols_dqa, Index rows_tau,
                              Index cols_tau) const {
  dynamics_width(op);
  const bool forward = op != kJointSpace;
  if (rows_dqa != n || cols_dqa != na_ || (forward && (rows_tau != n || cols_tau != na_)))
    throw std::invalid_argument("dqa and tau_a must have one row of na entries per sample");
}

VectorXd ChainKernel::dynamics_closed(int op, const VectorXd &q, const VectorXd &dqa,
                                      const VectorXd &tau, double accepted) {
  check_sizes(op, 1, 1, dqa.size(), 1, tau.size());
  if (q.size() != model.nq) throw std::invalid_argument("q must have nq entries");
  q_ = q;
  evaluate(q_, r_, P_);
  if (!(r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
  VectorXd out(dynamics_width(op));
  dynamics_at(op, dqa, tau, out);
  return out;
}

MatrixXd ChainKernel::dynamics_closed_batch(int op, const MatrixXd &Q, const MatrixXd &DQA,
                                            const MatrixXd &TAU, double accepted) {
  check_sizes(op, Q.rows(), DQA.rows(), DQA.cols(), TAU.rows(), TAU.cols());
  if (Q.cols() != model.nq) throw std::invalid_argument("Q must have nq columns");
  MatrixXd out(dynamics_width(op), Q.rows());  // a column per sample: the threads write apart
  const MatrixXd Qt = Q.transpose(), Vt = DQA.transpose();
  // tau_a's columns; none for the joint-space model, which ignores TAU (any shape)
  const MatrixXd Tt = op == kJointSpace ? MatrixXd(0, Q.rows()) : MatrixXd(TAU.transpose());
  parallel(*this, Q.rows(), [&](ChainKernel &k, Index s) {  // threads.hpp
    k.q_ = Qt.col(s);
    k.evaluate(k.q_, k.r_, k.P_);
    if (!(k.r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
    k.dynamics_at(op, Vt.col(s), Tt.col(s), out.col(s));
  });
  return out.transpose();
}

VectorXd ChainKernel::dynamics_from(int op, const VectorXd &q0, const VectorXd &qa,
                                    const VectorXd &dqa, const VectorXd &tau, bool first) {
  check_sizes(op, 1, 1, dqa.size(), 1, tau.size());
  if (q0.size() != model.nq || qa.size() != na_)
    throw std::invalid_argument("q0 must have nq entries and qa na");
  q_ = q0;
  follow(qa, first, false);
  VectorXd out(dynamics_width(op));
  dynamics_at(op, dqa, tau, out);
  return out;
}

MatrixXd ChainKernel::dynamics_motion(int op, const VectorXd &q0, const MatrixXd &QA,
                                      const MatrixXd &DQA, const MatrixXd &TAU, bool first) {
  check_sizes(op, QA.rows(), DQA.rows(), DQA.cols(), TAU.rows(), TAU.cols());
  if (q0.size() != model.nq || QA.cols() != na_)
    throw std::invalid_argument("q0 must have nq entries and QA na columns");
  MatrixXd out(QA.rows(), dynamics_width(op));
  VectorXd row(out.cols());
  q_ = q0;
  bool known = false;
  for (Index k = 0; k < QA.rows(); ++k) {
    qa_k_ = QA.row(k).transpose();  // kept: no temporary per sample
    follow(qa_k_, first && k == 0, known);
    dynamics_at(op, DQA.row(k).transpose(), TAU.row(k).transpose(), row);
    out.row(k) = row.transpose();
    known = true;  // P_, X_ (from factor()) and sig_ belong to q_
  }
  return out;
}

}  // namespace noc_kernel
