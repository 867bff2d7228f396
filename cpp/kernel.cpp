// noc._kernel: the compiled per-sample inverse dynamics of a closed chain (method "fast").
//
// A chain of point and weld closures (Pinocchio 4 anchor constraints), dof == na and no idle
// coordinate: Phi_u square, or with redundant rows of full column rank. Per sample:
// the closure rows and Phi in the closures' frames c1 (sign p2 - p1), the explicit inverse of
// Phi_u (LU) with its exact 1-norm condition number (with redundant rows, of the normal
// equations or of a QR's R, and the check that Phi_a lies in the range of Phi_u),
// dq_u = -Phi_u^-1 Phi dq_a,
// ddq_u = -Phi_u^-1 (Phi_a ddqa + gamma) from the anchors' acceleration errors, rnea and
// tau_a = tree_a - Phi_a^T Phi_u^-T tree_u (= L^T rnea). The completion from qa is the
// predictor-corrector of noc.model.tracking.follow (the prediction by X = Phi_u^-1 Phi_a,
// Newton's steps with halving, the sign of det Phi_u and the jump test); anything that route
// would not accept at once raises KernelFallback, and the Python layer then reruns the call on
// its own path, which reports the error or subdivides. The Python layer validates the inputs.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/constraints.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial/explog.hpp>

namespace bp = boost::python;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using pinocchio::Data;
using pinocchio::Model;
using pinocchio::SE3;

namespace {

// A reason to hand the call back to the Python path (which reports it or handles it).
struct KernelFallback : std::runtime_error {
  using std::runtime_error::runtime_error;
};

PyObject *fallback_type = nullptr;

void translate(const KernelFallback &e) { PyErr_SetString(fallback_type, e.what()); }

constexpr double kContraction = 0.5;      // tracking.CONTRACTION
constexpr double kFloor = 1e-9;           // tracking._FLOOR
constexpr double kMinFraction = 5.9604644775390625e-08;  // tracking.MIN_FRACTION = 2^-24
constexpr int kMaxSteps = 10000;          // tracking.MAX_STEPS
constexpr double kFirstStep = 0.05;       // tracking.FIRST_STEP
constexpr double kPolished = 1e-15;       // newton._POLISHED
constexpr double kNormalMax = 1e3;        // _linalg.NORMAL_MAX
constexpr double kConsistency = 1e-8;     // sample.rates.CONSISTENCY

double norm1(const MatrixXd &A) { return A.cwiseAbs().colwise().sum().maxCoeff(); }

std::vector<Eigen::Index> indices(const VectorXd &v) {
  std::vector<Eigen::Index> out(static_cast<size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out[static_cast<size_t>(i)] = static_cast<Eigen::Index>(v[i]);
  return out;
}

SE3 placement(const MatrixXd &M, Eigen::Index row) {
  return SE3(M.block<3, 3>(row, 0), M.block<3, 1>(row, 3));
}

class InverseKernel {
 public:
  // model: the chain's pin.Model (referenced, not copied); closures (K, 3): weld flag,
  // joint1, joint2;
  // placements (8 K, 4): the homogeneous placements of c1 in joint1 and c2 in joint2;
  // idx_a, idx_u: velocity indices; idx_qa: configuration indices of the actuated joints.
  InverseKernel(bp::object model, const MatrixXd &closures, const MatrixXd &placements,
                const VectorXd &idx_a, const VectorXd &idx_u, const VectorXd &idx_qa,
                const VectorXd &mode_rows, double tol, int max_iter, double near_singular)
      : model_obj_(model), model_(bp::extract<const Model &>(model_obj_)()), data_(model_),
        ia_(indices(idx_a)), iu_(indices(idx_u)),
        iqa_(indices(idx_qa)), mode_rows_(indices(mode_rows)), tol_(tol),
        max_iter_(max_iter), near_(near_singular) {
    nv_ = model_.nv;
    na_ = static_cast<Eigen::Index>(ia_.size());
    nu_ = static_cast<Eigen::Index>(iu_.size());
    Eigen::Index row = 0;
    for (Eigen::Index k = 0; k < closures.rows(); ++k) {
      const bool weld = closures(k, 0) != 0.0;
      const auto j1 = static_cast<pinocchio::JointIndex>(closures(k, 1));
      const auto j2 = static_cast<pinocchio::JointIndex>(closures(k, 2));
      const SE3 M1 = placement(placements, 8 * k), M2 = placement(placements, 8 * k + 4);
      if (weld) {
        welds_.emplace_back(model_, j1, M1, j2, M2);
        weld_rows_.push_back(row);
        row += 6;
      } else {
        points_.emplace_back(model_, j1, M1, j2, M2);
        point_rows_.push_back(row);
        row += 3;
      }
    }
    for (const auto &m : points_) point_datas_.push_back(m.createData());
    for (const auto &m : welds_) weld_datas_.push_back(m.createData());
    nc_ = row;
    if (nc_ < nu_ || static_cast<Eigen::Index>(mode_rows_.size()) != nu_)
      throw std::invalid_argument(
          "the kernel needs at least as many closure rows as passive velocities");
    Pm_.resize(nu_, nu_);
    r_.resize(nc_); r_new_.resize(nc_);
    P_.resize(nc_, nv_); P_new_.resize(nc_, nv_);
    Pu_.resize(nc_, nu_); Pa_.resize(nc_, na_); inv_.resize(nu_, nc_); X_.resize(nu_, na_);
    dv_.resize(nv_); dq_.resize(nv_); ddq_.resize(nv_); e_.resize(nc_);
    q_.resize(model_.nq); q_pred_.resize(model_.nq); q_new_.resize(model_.nq);
    q_try_.resize(model_.nq);
  }

  Eigen::Index nq() const { return model_.nq; }

  // The closure residual and Phi (closures' frames) at q into r, P: one computeJointJacobians.
  void evaluate(const VectorXd &q, VectorXd &r, MatrixXd &P) {
    pinocchio::computeJointJacobians(model_, data_, q);
    P.setZero();  // the anchors write the columns of their joints' support only
    for (size_t i = 0; i < points_.size(); ++i) {
      auto &cd = point_datas_[i];
      points_[i].calc(model_, data_, cd);
      points_[i].jacobian(model_, data_, cd, P.middleRows(point_rows_[i], 3));
      r.segment<3>(point_rows_[i]) = cd.constraint_position_error;
    }
    for (size_t i = 0; i < welds_.size(); ++i) {
      auto &cd = weld_datas_[i];
      welds_[i].calc(model_, data_, cd);
      welds_[i].jacobian(model_, data_, cd, P.middleRows(weld_rows_[i], 6));
      r.segment<3>(weld_rows_[i]) = cd.c1Mc2.translation();
      r.segment<3>(weld_rows_[i] + 3) = pinocchio::log3(cd.c1Mc2.rotation());
    }
  }

  void split(const MatrixXd &P) {
    for (Eigen::Index j = 0; j < nu_; ++j) Pu_.col(j) = P.col(iu_[static_cast<size_t>(j)]);
    for (Eigen::Index j = 0; j < na_; ++j) Pa_.col(j) = P.col(ia_[static_cast<size_t>(j)]);
  }

  // The sign of det of the block of Phi_u that decides the mode (tracking.signature).
  int signature(const MatrixXd &P) {
    for (Eigen::Index i = 0; i < nu_; ++i)
      for (Eigen::Index j = 0; j < nu_; ++j)
        Pm_(i, j) = P(mode_rows_[static_cast<size_t>(i)], iu_[static_cast<size_t>(j)]);
    const double d = Pm_.partialPivLu().determinant();
    if (!std::isfinite(d)) return 0;
    return (d > 0.0) - (d < 0.0);
  }

  // X = Phi_u^-1 Phi_a at P; false where Phi_u is singular (no prediction).
  bool tangent(const MatrixXd &P) {
    split(P);
    if (nc_ == nu_) {
      Eigen::FullPivLU<MatrixXd> lu(Pu_);
      if (!lu.isInvertible()) return false;
      X_ = lu.solve(Pa_);
    } else {  // redundant rows: the normal equations
      Eigen::FullPivLU<MatrixXd> lu(Pu_.transpose() * Pu_);
      if (!lu.isInvertible()) return false;
      X_ = lu.solve(Pu_.transpose() * Pa_);
    }
    return X_.allFinite();
  }

  // Newton on the passive coordinates from q (in place), qa put in; r_, P_ hold the pass.
  // false: not converged (the tracking halves its step); KernelFallback: a step the LU
  // cannot give (the Python path's least squares takes over).
  bool newton(const VectorXd &qa, VectorXd &q) {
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
        pinocchio::integrate(model_, q, (h == 1.0 ? dv_ : VectorXd(h * dv_)), q_try_);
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
      pinocchio::integrate(model_, q, dv_, q_try_);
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
  void step_into(VectorXd &dv) {
    split(P_);
    VectorXd x = nc_ == nu_ ? VectorXd(Pu_.partialPivLu().solve(r_))
                            : VectorXd((Pu_.transpose() * Pu_).partialPivLu().solve(
                                  Pu_.transpose() * r_));
    const double xx = x.squaredNorm(), bb = r_.squaredNorm(), scale = Pu_.cwiseAbs().maxCoeff();
    if (!(std::isfinite(xx) && xx * scale * scale <= 1e20 * bb))
      throw KernelFallback("a Newton step the LU solve cannot give");
    for (Eigen::Index j = 0; j < nu_; ++j) dv[iu_[static_cast<size_t>(j)]] = -x[j];
  }

  // From a closed q_ (with P_, X_, sig_ of it when have_tangent) to qa, in q_'s mode.
  void follow(const VectorXd &qa, bool first, bool known) {
    VectorXd qa0(na_);
    for (Eigen::Index i = 0; i < na_; ++i) qa0[i] = q_[iqa_[static_cast<size_t>(i)]];
    const VectorXd delta = qa - qa0;
    if (!(delta.array() != 0.0).any()) {
      if (!newton(qa, q_)) throw KernelFallback("not closed");
      sig_ = signature(P_);
      return;
    }
    if (!known) {
      evaluate(q_, r_, P_);
      have_x_ = tangent(P_);
      sig_ = signature(P_);
    }
    MatrixXd P = P_;
    const double span = delta.cwiseAbs().maxCoeff();
    double t = 0.0, h = first ? std::min(1.0, kFirstStep / span) : 1.0;
    const double h_max = h;
    VectorXd target(na_), dqa(na_);
    for (int it = 0; it < kMaxSteps; ++it) {
      h = std::min(h, 1.0 - t);
      const bool last = t + h >= 1.0;
      target = last ? qa : VectorXd(qa0 + (t + h) * delta);
      for (Eigen::Index i = 0; i < na_; ++i) dqa[i] = target[i] - q_[iqa_[static_cast<size_t>(i)]];
      dv_.setZero();
      for (Eigen::Index i = 0; i < na_; ++i) dv_[ia_[static_cast<size_t>(i)]] = dqa[i];
      if (have_x_) {
        const VectorXd du = -(X_ * dqa);
        for (Eigen::Index j = 0; j < nu_; ++j) dv_[iu_[static_cast<size_t>(j)]] = du[j];
      }
      pinocchio::integrate(model_, q_, dv_, q_pred_);
      const double step = dv_.norm();
      q_new_ = q_pred_;
      bool ok = false;
      int sig_new = 0;
      if (newton(target, q_new_)) {
        sig_new = signature(P_);
        VectorXd d(nv_);
        pinocchio::difference(model_, q_pred_, q_new_, d);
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
        P = P_;
        have_x_ = tangent(P);
        if (t >= 1.0) return;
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

  // tau_a at the closed q_ (P_ holds Phi there), from dqa, ddqa; dq_, ddq_ set.
  void inverse_at(const VectorXd &dqa, const VectorXd &ddqa, Eigen::Ref<VectorXd> tau) {
    split(P_);
    if (nc_ == nu_) {  // the explicit inverse and its exact 1-norm condition number
      inv_ = Pu_.partialPivLu().inverse();
      if (!(norm1(Pu_) * norm1(inv_) <= near_)) throw KernelFallback("Phi_u is near singular");
    } else {  // redundant rows: the normal equations while well conditioned, else QR (_linalg)
      const MatrixXd G = Pu_.transpose() * Pu_;
      const MatrixXd G_inv = G.partialPivLu().inverse();
      const double cond = norm1(G) * norm1(G_inv);
      if (cond < kNormalMax) {
        if (!(std::sqrt(cond) <= near_)) throw KernelFallback("Phi_u is near singular");
        inv_ = G_inv * Pu_.transpose();
      } else {  // Householder QR, no pivoting: the 1-norm condition number of R
        Eigen::HouseholderQR<MatrixXd> qr(Pu_);
        const MatrixXd R = qr.matrixQR().topRows(nu_).triangularView<Eigen::Upper>();
        const MatrixXd R_inv = R.triangularView<Eigen::Upper>().solve(
            MatrixXd::Identity(nu_, nu_));
        if (!(norm1(R) * norm1(R_inv) <= near_)) throw KernelFallback("Phi_u is near singular");
        const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(nc_, nu_);
        inv_ = R_inv * Q.transpose();
      }
      // Phi_a in the range of Phi_u (sample.rates: the gap of the NOC's consistency)
      const MatrixXd Mx = inv_ * P_;
      if (!((P_ - Pu_ * Mx).cwiseAbs().maxCoeff() <= kConsistency))
        throw KernelFallback("the closures constrain the actuated joints here");
    }
    X_ = inv_ * Pa_;
    have_x_ = true;
    dq_.setZero();
    for (Eigen::Index i = 0; i < na_; ++i) dq_[ia_[static_cast<size_t>(i)]] = dqa[i];
    const VectorXd du = -(inv_ * (P_ * dq_));
    for (Eigen::Index j = 0; j < nu_; ++j) dq_[iu_[static_cast<size_t>(j)]] = du[j];
    ddq_.setZero();
    for (Eigen::Index i = 0; i < na_; ++i) ddq_[ia_[static_cast<size_t>(i)]] = ddqa[i];
    pinocchio::forwardKinematics(model_, data_, q_, dq_, ddq_);
    for (size_t i = 0; i < points_.size(); ++i) {
      points_[i].calc(model_, data_, point_datas_[i]);
      e_.segment<3>(point_rows_[i]) = point_datas_[i].constraint_acceleration_error;
    }
    for (size_t i = 0; i < welds_.size(); ++i) {
      welds_[i].calc(model_, data_, weld_datas_[i]);
      e_.segment<6>(weld_rows_[i]) = weld_datas_[i].constraint_acceleration_error;
    }
    const VectorXd ddu = -(inv_ * e_);
    for (Eigen::Index j = 0; j < nu_; ++j) ddq_[iu_[static_cast<size_t>(j)]] = ddu[j];
    const VectorXd &tree = pinocchio::rnea(model_, data_, q_, dq_, ddq_);
    VectorXd tree_u(nu_);
    for (Eigen::Index j = 0; j < nu_; ++j) tree_u[j] = tree[iu_[static_cast<size_t>(j)]];
    const VectorXd lam = inv_.transpose() * tree_u;
    for (Eigen::Index i = 0; i < na_; ++i) tau[i] = tree[ia_[static_cast<size_t>(i)]];
    tau.noalias() -= Pa_.transpose() * lam;
    if (!tau.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
      throw KernelFallback("a result overflows");
  }

  // One sample at a closed q (nq,): tau_a (na,).
  VectorXd inverse_closed(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa) {
    q_ = q;
    evaluate(q_, r_, P_);
    VectorXd tau(na_);
    inverse_at(dqa, ddqa, tau);
    return tau;
  }

  // Rows of closed configurations Q (N, nq): tau_a (N, na).
  // A closed form whose residual exceeds ``accepted`` is handed back.
  MatrixXd inverse_closed_batch(const MatrixXd &Q, const MatrixXd &DQA, const MatrixXd &DDQA,
                                double accepted) {
    MatrixXd tau(Q.rows(), na_);
    VectorXd t(na_);
    for (Eigen::Index k = 0; k < Q.rows(); ++k) {
      q_ = Q.row(k).transpose();
      evaluate(q_, r_, P_);
      if (!(r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
      inverse_at(DQA.row(k).transpose(), DDQA.row(k).transpose(), t);
      tau.row(k) = t.transpose();
    }
    return tau;
  }

  // A motion (N, na) from a closed start q0 (nq,): the first sample by continuation (first)
  // or one step, each later one from the previous. Returns tau_a (N, na); last_q() the end.
  MatrixXd inverse_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                          const MatrixXd &DDQA, bool first) {
    MatrixXd tau(QA.rows(), na_);
    VectorXd t(na_);
    q_ = q0;
    bool known = false;
    for (Eigen::Index k = 0; k < QA.rows(); ++k) {
      follow(QA.row(k).transpose(), first && k == 0, known);
      // P_ is the pass at q_; the forward kinematics of inverse_at leaves oMi at q_ too
      inverse_at(DQA.row(k).transpose(), DDQA.row(k).transpose(), t);
      tau.row(k) = t.transpose();
      known = true;  // P_, X_ (from inverse_at) and sig_ belong to q_
    }
    return tau;
  }

  // One sample from a closed start q0 (nq,), by continuation (first) or one step: tau_a (na,).
  VectorXd inverse_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                        const VectorXd &ddqa, bool first) {
    q_ = q0;
    follow(qa, first, false);
    VectorXd tau(na_);
    inverse_at(dqa, ddqa, tau);
    return tau;
  }

  // One sample at a configuration that should close (a closed form): tau_a (na,), or handed
  // back if its residual exceeds ``accepted``.
  VectorXd inverse_closed_checked(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                                  double accepted) {
    q_ = q;
    evaluate(q_, r_, P_);
    if (!(r_.norm() <= accepted)) throw KernelFallback("the closed form does not close");
    VectorXd tau(na_);
    inverse_at(dqa, ddqa, tau);
    return tau;
  }

  // Whether q (nq,, normalized) closes the loops to the chain's tol (a start as it is).
  bool closes(const VectorXd &q) {
    evaluate(q, r_new_, P_new_);
    return r_new_.norm() <= tol_;
  }

  VectorXd last_q() const { return q_; }

 private:
  bp::object model_obj_;  // the caller's pin.Model, kept alive: no copy, its edits seen
  const Model &model_;
  Data data_;
  std::vector<pinocchio::PointAnchorConstraintModel> points_;
  std::vector<pinocchio::PointAnchorConstraintData> point_datas_;
  std::vector<pinocchio::FrameAnchorConstraintModel> welds_;
  std::vector<pinocchio::FrameAnchorConstraintData> weld_datas_;
  std::vector<Eigen::Index> point_rows_, weld_rows_;
  std::vector<Eigen::Index> ia_, iu_, iqa_, mode_rows_;
  double tol_;
  int max_iter_;
  double near_;
  Eigen::Index nv_ = 0, na_ = 0, nu_ = 0, nc_ = 0;
  VectorXd r_, r_new_, dv_, dq_, ddq_, e_, q_, q_pred_, q_new_, q_try_;
  MatrixXd P_, P_new_, Pu_, Pa_, Pm_, inv_, X_;
  bool have_x_ = false;
  int sig_ = 0;
};

}  // namespace

BOOST_PYTHON_MODULE(_kernel) {
  eigenpy::enableEigenPy();
  bp::object fallback(bp::handle<>(PyErr_NewException("noc._kernel.KernelFallback",
                                                       PyExc_RuntimeError, nullptr)));
  bp::scope().attr("KernelFallback") = fallback;
  fallback_type = fallback.ptr();
  bp::register_exception_translator<KernelFallback>(&translate);
  bp::scope().attr("PINOCCHIO_VERSION") = std::string(PINOCCHIO_VERSION);
  bp::class_<InverseKernel, boost::noncopyable>(
      "InverseKernel",
      "The compiled inverse dynamics (method fast) of a chain of point and weld closures.",
      bp::init<bp::object, const MatrixXd &, const MatrixXd &, const VectorXd &,
               const VectorXd &, const VectorXd &, const VectorXd &, double, int, double>())
      .def("inverse_closed", &InverseKernel::inverse_closed)
      .def("inverse_closed_batch", &InverseKernel::inverse_closed_batch)
      .def("inverse_motion", &InverseKernel::inverse_motion)
      .def("inverse_from", &InverseKernel::inverse_from)
      .def("inverse_closed_checked", &InverseKernel::inverse_closed_checked)
      .def("closes", &InverseKernel::closes)
      .def("last_q", &InverseKernel::last_q);
}
