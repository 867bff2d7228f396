// The closure kinds beyond point and weld (revolute, prismatic, cylindrical, universal,
// planar, distance) and the joint couplings, for ClosureRows: the local rows of
// noc.model.kinds (c2 relative to c1, in c1; a coupling's row as it is), so that they stack
// with the anchors' rows in the local convention of noc.model.equations.
//
// Notation (noc.model.kinds): R1, p1 and R2, p2 the placements of c1 and c2 in {B};
// d = R1^T (p2 - p1); R = R1^T R2; a translation row is t . d, a rotation row n . (R b).
// The Jacobian rows are the exact derivatives of these (Newton converges quadratically) and
// the acceleration rows their exact second time derivatives (Phi ddq + gamma).
#include "kernel.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/spatial/skew.hpp>

namespace noc_kernel {

namespace {

constexpr auto kLWA = pinocchio::LOCAL_WORLD_ALIGNED;

MatrixXd rows3(const bp::object &o, const char *what) {
  const MatrixXd M = bp::extract<MatrixXd>(o);
  if (M.rows() && M.cols() != 3)
    throw std::invalid_argument(std::string("a kind's ") + what + " rows need 3 columns");
  return M;
}

// poly(x) for coefficients c in ascending powers (numpy.polynomial.polynomial.polyval).
double polyval(const VectorXd &c, double x) {
  double p = 0.0;
  for (Index i = c.size() - 1; i >= 0; --i) p = p * x + c[i];
  return p;
}

}  // namespace

// extra = (T (k, 3), N (m, 3), B (m, 3)) for the axis kinds, or (length,) for a distance.
Index ClosureRows::add_kind(const Model & /*model*/, pinocchio::JointIndex j1, const SE3 &M1,
                            pinocchio::JointIndex j2, const SE3 &M2, Index row,
                            const bp::tuple &extra) {
  Kind k{j1, j2, M1, M2, row, MatrixXd(0, 3), MatrixXd(0, 3), MatrixXd(0, 3), false, 0.0};
  if (bp::len(extra) == 1) {
    k.distance = true;
    k.length = bp::extract<double>(extra[0]);
    // the Python chain refuses a rod of zero length (a point closure): never reached here
    if (!(k.length > 0.0)) throw std::invalid_argument("a distance closure needs a length > 0");
    kinds.push_back(k);
    return 1;
  }
  if (bp::len(extra) != 3) throw std::invalid_argument("a kind's extras are (T, N, B)");
  k.T = rows3(extra[0], "T");
  k.N = rows3(extra[1], "N");
  k.B = rows3(extra[2], "B");
  if (k.N.rows() != k.B.rows()) throw std::invalid_argument("a kind's N and B differ in rows");
  kinds.push_back(k);
  return k.T.rows() + k.N.rows();
}

// extra = (indices (4,): iq1, iv1, iq2, iv2 (-1 without joint2); offsets (2,); c; dc; ddc).
Index ClosureRows::add_coupling(const Model &model, Index row, const bp::tuple &extra) {
  if (bp::len(extra) != 5) throw std::invalid_argument("a coupling's extras have 5 entries");
  const VectorXd idx = bp::extract<VectorXd>(extra[0]);
  const VectorXd off = bp::extract<VectorXd>(extra[1]);
  if (idx.size() != 4 || off.size() != 2)
    throw std::invalid_argument("a coupling's indices are (4,) and its offsets (2,)");
  const bool second = idx[2] >= 0;
  // the indices address q and dq directly: out of range would read past them
  if (!(idx[0] >= 0 && idx[0] < model.nq && idx[1] >= 0 && idx[1] < model.nv) ||
      (second && !(idx[2] < model.nq && idx[3] >= 0 && idx[3] < model.nv)))
    throw std::invalid_argument("a coupling's joint index is outside q or dq");
  Coupling c{row,
             static_cast<Index>(idx[0]),
             static_cast<Index>(idx[1]),
             second ? static_cast<Index>(idx[2]) : Index(-1),
             second ? static_cast<Index>(idx[3]) : Index(-1),
             off[0],
             off[1],
             bp::extract<VectorXd>(extra[2]),
             bp::extract<VectorXd>(extra[3]),
             bp::extract<VectorXd>(extra[4])};
  couplings.push_back(c);
  return 1;
}

// The residual and Phi rows of the kinds and couplings; computeJointJacobians(q) done
// (data.oMi and data.J), P already zeroed.
void ClosureRows::evaluate_kinds(const Model &model, Data &data, const VectorXd &q,
                                 VectorXd &r, MatrixXd &P) {
  for (const Kind &k : kinds) {
    const SE3 o1 = data.oMi[k.j1] * k.M1, o2 = data.oMi[k.j2] * k.M2;
    // getFrameJacobian writes the columns of the joint's support only
    J1_.setZero();
    J2_.setZero();
    pinocchio::getFrameJacobian(model, data, k.j1, k.M1, kLWA, J1_);
    pinocchio::getFrameJacobian(model, data, k.j2, k.M2, kLWA, J2_);
    const Eigen::Vector3d dp = o2.translation() - o1.translation();
    // J2_ becomes J2 - J1 in place: the products below then need no temporary (no heap)
    J2_.topRows<3>() -= J1_.topRows<3>();
    if (k.distance) {
      const double dist = dp.norm();
      r[k.row] = k.length - dist;
      P.row(k.row).noalias() = (-dp / dist).transpose() * J2_.topRows<3>();
      continue;
    }
    J2_.bottomRows<3>() -= J1_.bottomRows<3>();
    const Eigen::Matrix3d R1t = o1.rotation().transpose();
    const Eigen::Matrix3d R = R1t * o2.rotation();
    const Eigen::Vector3d d = R1t * dp;
    const Eigen::Matrix3d dR1t = pinocchio::skew(d) * R1t;
    lin_.noalias() = R1t * J2_.topRows<3>();
    lin_.noalias() += dR1t * J1_.bottomRows<3>();
    ang_.noalias() = R1t * J2_.bottomRows<3>();
    const Index nt = k.T.rows();
    for (Index i = 0; i < nt; ++i) {
      r[k.row + i] = k.T.row(i).dot(d);
      P.row(k.row + i).noalias() = k.T.row(i) * lin_;
    }
    for (Index i = 0; i < k.N.rows(); ++i) {
      const Eigen::Vector3d n = k.N.row(i).transpose();
      const Eigen::Vector3d S = R * k.B.row(i).transpose();
      r[k.row + nt + i] = n.dot(S);
      P.row(k.row + nt + i).noalias() = S.cross(n).transpose() * ang_;
    }
  }
  for (const Coupling &c : couplings) {
    const double x = c.iq2 < 0 ? 0.0 : q[c.iq2] - c.offset2;
    r[c.row] = q[c.iq1] - c.offset1 - polyval(c.c, x);
    P(c.row, c.iv1) = 1.0;
    if (c.iv2 >= 0) P(c.row, c.iv2) -= polyval(c.dc, x);
  }
}

// Phi ddq + gamma of the kinds and couplings into e; forwardKinematics(q, dq, ddq) done
// (data.oMi, data.v, data.a).
void ClosureRows::acceleration_kinds(const Model &model, const Data &data, const VectorXd &q,
                                     const VectorXd &dq, const VectorXd &ddq,
                                     VectorXd &e) const {
  for (const Kind &k : kinds) {
    const SE3 o1 = data.oMi[k.j1] * k.M1, o2 = data.oMi[k.j2] * k.M2;
    const auto v1 = pinocchio::getFrameVelocity(model, data, k.j1, k.M1, kLWA);
    const auto v2 = pinocchio::getFrameVelocity(model, data, k.j2, k.M2, kLWA);
    const auto a1 = pinocchio::getFrameClassicalAcceleration(model, data, k.j1, k.M1, kLWA);
    const auto a2 = pinocchio::getFrameClassicalAcceleration(model, data, k.j2, k.M2, kLWA);
    const Eigen::Vector3d dp = o2.translation() - o1.translation();
    const Eigen::Vector3d dv = v2.linear() - v1.linear();
    const Eigen::Vector3d da = a2.linear() - a1.linear();
    if (k.distance) {
      const double dist = dp.norm();
      const Eigen::Vector3d u = dp / dist;
      const double udv = u.dot(dv);
      e[k.row] = -(u.dot(da) + (dv.dot(dv) - udv * udv) / dist);
      continue;
    }
    const Eigen::Matrix3d R1t = o1.rotation().transpose();
    const Eigen::Vector3d w1 = R1t * v1.angular(), al1 = R1t * a1.angular();
    const Eigen::Vector3d d = R1t * dp;
    // d'' in c1: the relative acceleration seen from the rotating frame c1
    const Eigen::Vector3d dd = R1t * da - 2.0 * w1.cross(R1t * dv) - al1.cross(d) +
                               w1.cross(w1.cross(d));
    const Eigen::Vector3d w = R1t * (v2.angular() - v1.angular());
    const Eigen::Vector3d dw = R1t * (a2.angular() - a1.angular()) - w1.cross(w);
    const Eigen::Matrix3d R = R1t * o2.rotation();
    const Index nt = k.T.rows();
    for (Index i = 0; i < nt; ++i) e[k.row + i] = k.T.row(i).dot(dd);
    for (Index i = 0; i < k.N.rows(); ++i) {
      const Eigen::Vector3d S = R * k.B.row(i).transpose();
      e[k.row + nt + i] = k.N.row(i).dot(dw.cross(S) + w.cross(w.cross(S)));
    }
  }
  for (const Coupling &c : couplings) {
    double out = ddq[c.iv1];
    if (c.iv2 >= 0) {
      const double x = q[c.iq2] - c.offset2, v = dq[c.iv2];
      out -= polyval(c.dc, x) * ddq[c.iv2] + polyval(c.ddc, x) * v * v;
    }
    e[c.row] = out;
  }
}

// The exact time derivative of evaluate_kinds' rows along dq, times L (KindRows.jacobian_rate
// and CouplingRows.jacobian_rate). With J1, J2 the frames' LWA Jacobians, dJ1, dJ2 their
// rates, Jv = J2_lin - J1_lin, v = Jv dq, w1 = R1^T J1_ang dq, d_dot = R1^T v - w1 x d:
//   translation rows t . (-[w1] R1^T Jv + R1^T dJv_lin + [d_dot] R1^T J1_ang
//                         + [d] (-[w1] R1^T J1_ang + R1^T dJ1_ang)),
//   rotation rows (S_dot x n)^T C + (S x n)^T C_dot with C = R1^T (J2_ang - J1_ang),
//                 S = R b, S_dot = (C dq) x S, C_dot = -[w1] C + R1^T (dJ2_ang - dJ1_ang),
//   a distance row -(du^T Jv + u^T dJv_lin), u = dp / |dp|, du = (v - u (u . v)) / |dp|,
//   a coupling's row -poly''(x) dq2 e2.
void ClosureRows::rates_kinds(const Model &model, Data &data, const VectorXd &q,
                              const VectorXd &dq, const MatrixXd &L, MatrixXd &W) const {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  using pinocchio::skew;
  const Index nv = model.nv;
  MatrixXd J1(6, nv), J2(6, nv), dJ1(6, nv), dJ2(6, nv), lin(3, nv), ang(3, nv);
  for (const Kind &k : kinds) {
    const SE3 o1 = data.oMi[k.j1] * k.M1, o2 = data.oMi[k.j2] * k.M2;
    J1.setZero();
    J2.setZero();
    dJ1.setZero();
    dJ2.setZero();
    pinocchio::getFrameJacobian(model, data, k.j1, k.M1, kLWA, J1);
    pinocchio::getFrameJacobian(model, data, k.j2, k.M2, kLWA, J2);
    add_point_rate(model, data, k.j1, o1.translation(), 1.0, dJ1);
    add_point_rate(model, data, k.j2, o2.translation(), 1.0, dJ2);
    const Vector3d dp = o2.translation() - o1.translation();
    const MatrixXd Jv = J2.topRows<3>() - J1.topRows<3>();
    const MatrixXd dJv = dJ2.topRows<3>() - dJ1.topRows<3>();
    const Vector3d v = Jv * dq;
    if (k.distance) {
      const double dist = dp.norm();
      const Vector3d u = dp / dist;
      const Vector3d du = (v - u * u.dot(v)) / dist;
      W.row(k.row).noalias() = -((du.transpose() * Jv + u.transpose() * dJv) * L);
      continue;
    }
    const Matrix3d R1t = o1.rotation().transpose();
    const Vector3d w1 = R1t * (J1.bottomRows<3>() * dq);
    const Vector3d d = R1t * dp;
    const Vector3d d_dot = R1t * v - w1.cross(d);
    const MatrixXd Bw = R1t * J1.bottomRows<3>();
    lin.noalias() = -skew(w1) * (R1t * Jv);
    lin.noalias() += R1t * dJv;
    lin.noalias() += skew(d_dot) * Bw;
    lin.noalias() += skew(d) * (R1t * dJ1.bottomRows<3>() - skew(w1) * Bw);
    const MatrixXd C = R1t * (J2.bottomRows<3>() - J1.bottomRows<3>());
    const Vector3d w = C * dq;
    ang.noalias() = -skew(w1) * C;
    ang.noalias() += R1t * (dJ2.bottomRows<3>() - dJ1.bottomRows<3>());  // C_dot
    const Matrix3d R = R1t * o2.rotation();
    const Index nt = k.T.rows();
    for (Index i = 0; i < nt; ++i) W.row(k.row + i).noalias() = (k.T.row(i) * lin) * L;
    for (Index i = 0; i < k.N.rows(); ++i) {
      const Vector3d n = k.N.row(i).transpose();
      const Vector3d S = R * k.B.row(i).transpose();
      const Vector3d S_dot = w.cross(S);
      W.row(k.row + nt + i).noalias() =
          (S_dot.cross(n).transpose() * C + S.cross(n).transpose() * ang) * L;
    }
  }
  for (const Coupling &c : couplings) {
    W.row(c.row).setZero();
    if (c.iv2 < 0) continue;
    const double x = q[c.iq2] - c.offset2;
    W.row(c.row).noalias() = -(polyval(c.ddc, x) * dq[c.iv2]) * L.row(c.iv2);
  }
}

// The rows as the kernel computes them, on its own data (the tests compare them with the
// Python rows); a vector of another size is refused (it would be read past its end).
bp::tuple closure_rows(ChainKernel &kernel, const VectorXd &q) {
  const Model &model = kernel.model;
  if (q.size() != model.nq) throw std::invalid_argument("q must have shape (nq,)");
  VectorXd r(kernel.rows.size());
  MatrixXd P(kernel.rows.size(), model.nv);
  kernel.kinematics(q);
  kernel.q_data_.resize(0);  // the kernel's data is no longer its closure pass's
  kernel.rows.evaluate(model, kernel.data, q, r, P);
  return bp::make_tuple(r, P);
}

VectorXd closure_accelerations(ChainKernel &kernel, const VectorXd &q, const VectorXd &dq,
                               const VectorXd &ddq) {
  const Model &model = kernel.model;
  if (q.size() != model.nq || dq.size() != model.nv || ddq.size() != model.nv)
    throw std::invalid_argument("q, dq, ddq must have shapes (nq,), (nv,), (nv,)");
  VectorXd e(kernel.rows.size());
  pinocchio::forwardKinematics(model, kernel.data, q, dq, ddq);
  kernel.q_data_.resize(0);
  kernel.rows.acceleration(model, kernel.data, q, dq, ddq, e);
  return e;
}

}  // namespace noc_kernel
