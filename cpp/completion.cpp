// The closure pass, Newton's method on the passive coordinates and the tracking of
// noc.model.tracking (the completion from qa), for ChainKernel.
#include "kernel.hpp"

#include <algorithm>

#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

namespace noc_kernel {

void ChainKernel::kinematics(const VectorXd &q) {
  if (hand_on_)
    hand_.run(model, data, q);
  else
    pinocchio::computeJointJacobians(model, data, q);
}

// The closure residual and Phi at q into r, P: one kinematic pass.
void ChainKernel::evaluate(const VectorXd &q, VectorXd &r, MatrixXd &P) {
  kinematics(q);
  q_data_ = q;  // the pass that world_motion (passes.cpp) reuses
  rows.evaluate(model, data, q, r, P);
}


void ChainKernel::split(const MatrixXd &P) {
  ensure_x();  // a pending X_ of the Pa_ at hand
  // columns of nc_ contiguous doubles (column-major, sized once): plain copies
  const double *p = P.data();
  for (Eigen::Index j = 0; j < nu_; ++j)
    std::copy_n(p + iu_[static_cast<size_t>(j)] * nc_, nc_, Pu_.data() + j * nc_);
  for (Eigen::Index j = 0; j < na_; ++j)
    std::copy_n(p + ia_[static_cast<size_t>(j)] * nc_, nc_, Pa_.data() + j * nc_);
}

// The sign of det of the block of Phi_u that decides the mode (tracking.signature).
int ChainKernel::signature(const MatrixXd &P) {
  if (ni_) return idle_signature(P);  // idle coordinates: the reduced block (hybrid.cpp)
  if (blocked()) return block_signature(P);  // independent loops (blocks.cpp)
  for (Eigen::Index i = 0; i < nu_; ++i)
    for (Eigen::Index j = 0; j < nu_; ++j)
      Pm_(i, j) = P(mode_rows_[static_cast<size_t>(i)], iu_[static_cast<size_t>(j)]);
  lu_w_.compute(Pm_);
  const double d = lu_w_.determinant();  // 0 where singular
  if (!std::isfinite(d)) return 0;
  return (d > 0.0) - (d < 0.0);
}

// X = Phi_u^-1 Phi_a at P; false where Phi_u is singular (no prediction).
bool ChainKernel::tangent(const MatrixXd &P) {
  if (ni_) return idle_tangent(P);  // idle coordinates: minimum-norm (hybrid.cpp)
  split(P);
  if (blocked()) return block_tangent();  // independent loops (blocks.cpp)
  // singular: a zero pivot (tracking.tangent's LU or explicit inverse refuses it too)
  if (nc_ == nu_) {
    if (!lu_w_.compute(Pu_)) return false;
    X_ = Pa_;
  } else {  // redundant rows: the normal equations
    G_.resize(nu_, nu_);  // no-ops: the shapes of small_atb's results (sized once)
    X_.resize(nu_, na_);
    small_atb(Pu_, Pu_, G_);
    if (!lu_w_.compute(G_)) return false;
    small_atb(Pu_, Pa_, X_);
  }
  lu_w_.solve_in_place(X_);
  return X_.allFinite();
}

// Newton on the passive coordinates from q (in place), qa put in; r_, P_ hold the pass.
// false: not converged (the tracking halves its step); KernelFallback: a step the LU
// cannot give (the Python path's least squares takes over).
bool ChainKernel::newton(const VectorXd &qa, VectorXd &q) {
  for (Eigen::Index i = 0; i < na_; ++i) q[iqa_[static_cast<size_t>(i)]] = qa[i];
  evaluate(q, r_, P_);
  double norm = r_.norm();
  int steps = 0;
  dv_.setZero();
  while (norm > tol_) {
    if (steps >= max_iter_) return false;
    step_into(dv_);
    double h = 1.0, norm_new = 0.0;
    bool accepted = false;
    for (int i = 0; i < 10; ++i) {
      if (h == 1.0) {
        pinocchio::integrate(model, q, dv_, q_try_);
      } else {  // a shorter step (not a temporary per iteration: the ternary made one)
        dvh_ = h * dv_;
        pinocchio::integrate(model, q, dvh_, q_try_);
      }
      evaluate(q_try_, r_new_, P_new_);
      norm_new = r_new_.norm();
      if (norm_new < norm || norm_new <= tol_) { accepted = true; break; }
      h *= 0.5;
    }
    if (!accepted) return false;
    q.swap(q_try_); r_.swap(r_new_); P_.swap(P_new_);
    norm = norm_new;
    ++steps;
  }
  if (steps && norm > kPolished) {
    step_into(dv_);
    pinocchio::integrate(model, q, dv_, q_try_);
    evaluate(q_try_, r_new_, P_new_);
    if (r_new_.norm() < norm) {
      q.swap(q_try_); r_.swap(r_new_); P_.swap(P_new_);
    } else {
      evaluate(q, r_, P_);
    }
  }
  return true;
}

// dv_u = -x, x the LU solution of Phi_u x = r, of the normal equations with redundant rows
// (noc._linalg.least_squares without its SVD fallback).
void ChainKernel::step_into(VectorXd &dv) {
  split(P_);
  if (ni_) return idle_step(dv);  // idle coordinates: minimum-norm (hybrid.cpp)
  VectorXd &x = x_;
  if (blocked()) {
    block_step(x);  // independent loops (blocks.cpp)
  } else {
    bool ok;
    if (nc_ == nu_) {
      ok = lu_w_.compute(Pu_);
      x = r_;
    } else {
      G_.resize(nu_, nu_);
      x.resize(nu_);
      small_atb(Pu_, Pu_, G_);
      ok = lu_w_.compute(G_);
      small_atb(Pu_, r_, x);
    }
    if (!ok) throw KernelFallback("a Newton step the LU solve cannot give");  // a zero pivot
    lu_w_.solve_in_place(x);
  }
  const double xx = x.squaredNorm(), bb = r_.squaredNorm(), scale = Pu_.cwiseAbs().maxCoeff();
  if (!(std::isfinite(xx) && xx * scale * scale <= 1e20 * bb))
    throw KernelFallback("a Newton step the LU solve cannot give");
  for (Eigen::Index j = 0; j < nu_; ++j) dv[iu_[static_cast<size_t>(j)]] = -x[j];
}

// From a closed q_ (with P_, X_, sig_ of it when known) to qa, in q_'s mode. At the end,
// q_ with its pass P_ and sig_; not the tangent X_ (have_x_ false), which the callers' next
// factor() (or idle_factor()) at q_ gives.
void ChainKernel::follow(const VectorXd &qa, bool first, bool known) {
  VectorXd &qa0 = qa0_, &delta = delta_, &target = target_, &dqa = dqa_;  // work, sized once
  for (Eigen::Index i = 0; i < na_; ++i) qa0[i] = q_[iqa_[static_cast<size_t>(i)]];
  delta = qa - qa0;
  if (!(delta.array() != 0.0).any()) {
    if (!newton(qa, q_)) throw KernelFallback("not closed");
    sig_ = signature(P_);
    return;
  }
  if (!known) {
    evaluate(q_, r_, P_);
    have_x_ = tangent(P_);
    sig_ = signature(P_);
  } else {
    ensure_x();  // the tangent of factor() at q_
  }
  MatrixXd &P = P_keep_;  // Phi at q_, for the retries
  P = P_;
  const double span = delta.cwiseAbs().maxCoeff();
  double t = 0.0, h = first ? std::min(1.0, kFirstStep / span) : 1.0;
  const double h_max = h;
  for (int it = 0; it < kMaxSteps; ++it) {
    h = std::min(h, 1.0 - t);
    const bool last = t + h >= 1.0;
    if (last)
      target = qa;
    else
      target = qa0 + (t + h) * delta;
    for (Eigen::Index i = 0; i < na_; ++i) dqa[i] = target[i] - q_[iqa_[static_cast<size_t>(i)]];
    dv_.setZero();
    for (Eigen::Index i = 0; i < na_; ++i) dv_[ia_[static_cast<size_t>(i)]] = dqa[i];
    if (have_x_) {
      small_ab(X_, dqa, du_);  // du_ (nu,) sized once
      for (Eigen::Index j = 0; j < nu_; ++j) dv_[iu_[static_cast<size_t>(j)]] = -du_[j];
    }
    pinocchio::integrate(model, q_, dv_, q_pred_);
    const double step = dv_.norm();
    q_new_ = q_pred_;
    bool ok = false;
    int sig_new = 0;
    if (newton(target, q_new_)) {
      sig_new = signature(P_);
      VectorXd &d = jump_;
      pinocchio::difference(model, q_pred_, q_new_, d);
      double jump2 = 0.0;
      for (Eigen::Index j = 0; j < nu_; ++j) {
        const double dj = d[iu_[static_cast<size_t>(j)]];
        jump2 += dj * dj;
      }
      ok = !(sig_new != sig_ && sig_ != 0) && !(std::sqrt(jump2) > kContraction * step + kFloor);
    }
    if (ok) {
      t = last ? 1.0 : t + h;
      q_.swap(q_new_);
      sig_ = sig_new;
      if (t >= 1.0) {  // every caller factors Phi at q_ next, which gives X_ there
        have_x_ = false;
        return;
      }
      P = P_;
      have_x_ = tangent(P);
      h = std::min(2.0 * h, h_max);
      continue;
    }
    // restore the pass at q_ for the next try
    P_ = P;
    h *= 0.5;
    if (h < kMinFraction) throw KernelFallback("the tracking cannot keep the mode");
  }
  throw KernelFallback("the tracking did not reach qa");
}

// Whether q (nq,, normalized) closes the loops to the chain's tol (a start as it is).
bool ChainKernel::closes(const VectorXd &q) {
  evaluate(q, r_new_, P_new_);
  return r_new_.norm() <= tol_;
}

MatrixXd ChainKernel::normalized_rows(const MatrixXd &Q) const {
  if (Q.cols() != model.nq) throw KernelFallback("configurations of the wrong width");
  MatrixXd out(Q.rows(), Q.cols());
  VectorXd q(model.nq);
  for (Index s = 0; s < Q.rows(); ++s) {
    q = Q.row(s).transpose();
    if (!q.allFinite() || !pinocchio::isNormalized(model, q, 1e-10))
      throw KernelFallback("a configuration off the manifold");
    pinocchio::normalize(model, q);
    out.row(s) = q.transpose();
  }
  return out;
}


}  // namespace noc_kernel
