// One kinematic pass instead of three for the inverse dynamics of ChainKernel (issue 26,
// speed): the velocities, the accelerations and the joint forces from the world Jacobian
// columns of the closure pass (computeJointJacobians at q_), in place of forwardKinematics(q,
// dq, ddq) and rnea(q, dq, ddq), which each recompute every joint's placement.
//
// In the world frame {0}, a column of data.J is a joint's motion subspace S carried by its
// body, oMi S. Where S is constant in the joint's own frame and the joint has no bias
// acceleration c (the joints of kWorldJoints), the column moves with the body's twist:
// d/dt (oMi S) = ov_i x (oMi S). Then, down the tree (a parent before its children),
//   ov_i = ov_parent + J_i dq_i,
//   oa_i = oa_parent + J_i ddq_i + ov_i x (J_i dq_i)   (the spatial acceleration d/dt ov_i),
// and up the tree, with oI_i the body's inertia in {0} and g the gravity,
//   of_i = oI_i (oa_i - g) + ov_i x* (oI_i ov_i) + the children's of (the first two terms
//   written at the body's centre of mass, and skipped, as zero, for a body without mass or
//   rotational inertia),
//   tau_i = J_i^T of_i + armature_i ddq_i,
// which is rnea's tau in {0}. The local data.v[i] = oMi^-1 ov_i and data.a[i] = oMi^-1 oa_i
// are what forwardKinematics(q, dq, ddq) leaves, for the closures' acceleration rows (at the
// joints those rows read: the others' data.v and data.a are not kept up to date).
// The joint-space model takes the same pass: data.ov and data.dJ = ov_i x J_i (what
// computeJointJacobiansTimeVariation computes) for the closures' rates, and eq. 32 body by
// body (joint_space_bodies) instead of crba, computeCoriolisMatrix and
// computeGeneralizedGravity. A model with any other joint (planar, composite, mimic,
// helical, spherical ZYX, ...) keeps Pinocchio's passes (world_ false).
#include "kernel.hpp"

#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/spatial/skew.hpp>

#include <set>

namespace noc_kernel {

namespace {

// The joints whose motion subspace is constant in their own frame, with no bias term.
const std::set<std::string> kWorldJoints = {
    "JointModelRX",         "JointModelRY",         "JointModelRZ",
    "JointModelRevoluteUnaligned",                  "JointModelRUBX",
    "JointModelRUBY",       "JointModelRUBZ",       "JointModelRevoluteUnboundedUnaligned",
    "JointModelPX",         "JointModelPY",         "JointModelPZ",
    "JointModelPrismaticUnaligned",                 "JointModelSpherical",
    "JointModelFreeFlyer",  "JointModelTranslation"};

using Vector6d = Eigen::Matrix<double, 6, 1>;

// m x n for twists [linear; angular] (Pinocchio's motion cross product).
inline Vector6d cross_motion(const Vector6d &m, const Vector6d &n) {
  return pinocchio::Motion(m).cross(pinocchio::Motion(n)).toVector();
}

}  // namespace

void ChainKernel::setup_world() {
  world_ok_ = model.njoints > 1;
  for (int i = 1; i < model.njoints; ++i)
    if (!kWorldJoints.count(model.joints[static_cast<size_t>(i)].shortname()))
      world_ok_ = false;
  world_ = world_ok_;
  // the joints whose data.v and data.a the closures' acceleration rows read (ClosureRows::
  // acceleration: each anchor's and each kind's two joints; the couplings read dq, ddq)
  read_.assign(static_cast<size_t>(model.njoints), false);
  // (the points' rows take the world twists: acceleration_points_world)
  for (const auto &m : rows.welds) read_[m.joint1_id] = read_[m.joint2_id] = true;
  for (const auto &k : rows.kinds) read_[k.j1] = read_[k.j2] = true;
  ov_.setZero(6, model.njoints);
  oa_.setZero(6, model.njoints);
  inc_.setZero(6, model.njoints);
  of_.setZero(6, model.njoints);
  tree_w_.setZero(nv_);
  q_data_.resize(0);
}

// data.J and data.oMi at q_: the closure pass's, unless another q was evaluated since.
void ChainKernel::jacobians_at_q() {
  if (q_data_.size() == q_.size() && q_data_ == q_) return;
  kinematics(q_);
  q_data_ = q_;
}

// ov_ (the world twists) at (q_, dq), data.J at q_; each joint's own J_i dq_i into inc_.
void ChainKernel::world_twists(const VectorXd &dq) {
  jacobians_at_q();
  for (int i = 1; i < model.njoints; ++i) {
    const auto p = static_cast<Index>(model.parents[static_cast<size_t>(i)]);
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    Vector6d Jdq = data.J.col(iv) * dq[iv];  // fixed-size columns: no product dispatch
    for (int c = iv + 1; c < iv + n; ++c) Jdq += data.J.col(c) * dq[c];
    inc_.col(i) = Jdq;
    ov_.col(i) = ov_.col(p) + Jdq;
  }
}

// ov_, inc_, oa_ and data.v, data.a (at the joints in read_) at (q_, dq, ddq); data.J at q_.
void ChainKernel::world_motion(const VectorXd &dq, const VectorXd &ddq) {
  world_twists(dq);
  for (int i = 1; i < model.njoints; ++i) {
    const auto p = static_cast<Index>(model.parents[static_cast<size_t>(i)]);
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    inc_.col(i) = cross_motion(ov_.col(i), inc_.col(i));
    Vector6d a = oa_.col(p) + inc_.col(i);
    for (int c = iv; c < iv + n; ++c) a += data.J.col(c) * ddq[c];
    oa_.col(i) = a;
    if (!read_[static_cast<size_t>(i)]) continue;  // no closure row reads this joint's
    const SE3 &oMi = data.oMi[static_cast<size_t>(i)];
    data.v[static_cast<size_t>(i)] = oMi.actInv(pinocchio::Motion(Vector6d(ov_.col(i))));
    data.a[static_cast<size_t>(i)] = oMi.actInv(pinocchio::Motion(Vector6d(oa_.col(i))));
  }
}

// rnea(q_, dq_, ddq) by the world pass, after world_motion(dq_, .) (ov_, inc_ kept).
const VectorXd &ChainKernel::world_tree(const VectorXd &ddq) {
  const pinocchio::Motion &g = model.gravity;
  for (int i = 1; i < model.njoints; ++i) {
    const auto p = static_cast<Index>(model.parents[static_cast<size_t>(i)]);
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    Vector6d acc = oa_.col(p) + inc_.col(i);
    for (int c = iv; c < iv + n; ++c) acc += data.J.col(c) * ddq[c];
    oa_.col(i) = acc;
    const pinocchio::Inertia &body = model.inertias[static_cast<size_t>(i)];
    if (body.mass() == 0.0 && body.inertia().data().isZero(0.0)) {
      of_.col(i).setZero();  // a massless body (a joint's frame between two others): no force
      continue;              // of its own, exactly as the product would give for finite a, v
    }
    // oI (a - g) + v x* (oI v) at the origin of {0}, written at the centre of mass c: with
    // w, alpha the angular velocity and acceleration (alpha less g's angular part) and
    // v_c = v_o + w x c, the linear part F = m a_c, a_c = (a_o - g) + alpha x c + w x v_c,
    // and the angular part Iw alpha + w x (Iw w) + c x F, Iw = R I_c R^T (the rate of the
    // momentum [m v_c; Iw w + c x m v_c], whose c x m v_c has the rate c x m a_c)
    const SE3 &oMi = data.oMi[static_cast<size_t>(i)];
    const Eigen::Vector3d c = oMi.translation() + oMi.rotation() * body.lever();
    const Eigen::Vector3d w = ov_.col(i).tail<3>();
    const Eigen::Vector3d alpha = acc.tail<3>() - g.angular();
    const Eigen::Vector3d v_c = ov_.col(i).head<3>() + w.cross(c);
    const Eigen::Vector3d F =
        body.mass() * (acc.head<3>() - g.linear() + alpha.cross(c) + w.cross(v_c));
    const pinocchio::Symmetric3 Iw = body.inertia().rotate(oMi.rotation());
    of_.col(i).head<3>() = F;
    of_.col(i).tail<3>() = Iw * alpha + w.cross(Iw * w) + c.cross(F);
  }
  for (int i = model.njoints - 1; i >= 1; --i) {
    const auto p = static_cast<Index>(model.parents[static_cast<size_t>(i)]);
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    for (int c = iv; c < iv + n; ++c) tree_w_[c] = data.J.col(c).dot(of_.col(i));
    if (p > 0) of_.col(p) += of_.col(i);
  }
  tree_w_.array() += model.armature.array() * ddq.array();
  return tree_w_;
}

// data.ov[i] = ov_i and the columns of data.dJ, d/dt (oMi S) = ov_i x (oMi S), at (q_, dq):
// what computeJointJacobiansTimeVariation(q_, dq) leaves there for the closures' rates.
void ChainKernel::world_rates(const VectorXd &dq) {
  world_twists(dq);
  for (int i = 1; i < model.njoints; ++i) {
    const int iv = model.idx_vs[static_cast<size_t>(i)], n = model.nvs[static_cast<size_t>(i)];
    data.ov[static_cast<size_t>(i)] = pinocchio::Motion(Vector6d(ov_.col(i)));
    for (int c = iv; c < iv + n; ++c)
      data.dJ.col(c) = cross_motion(ov_.col(i), data.J.col(c));
  }
}

// Eq. 32 summed over the bodies that carry mass (noc.sample.bodies skips the others: M_i = 0),
// in Pinocchio's [linear; angular] order at each centre of mass c in {0}: a column of the
// twist map K_i is [J_lin + J_ang x c; J_ang] and its rate [dJ_lin + dJ_ang x c + J_ang x
// c_dot; dJ_ang] (over the joints that support the body), M_i = diag(m 1, R I_c R^T) and
// Omega_i M_i T_i = [0; omega x (I_w T_ang)]. Then I = sum T^T M T (symmetrised), C = sum
// T^T (M T_dot + Omega M T), tau_g = sum T_lin^T m g.
void ChainKernel::joint_space_bodies() {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  I_.setZero(na_, na_);
  C_.setZero(na_, na_);
  g_.setZero(na_);
  Tb_.resize(6, na_);
  Tdb_.resize(6, na_);
  MTb_.resize(6, na_);
  Gb_.resize(6, na_);
  const Vector3d g = model.gravity.linear();
  for (int i = 1; i < model.njoints; ++i) {
    const pinocchio::Inertia &body = model.inertias[static_cast<size_t>(i)];
    if (body.mass() == 0.0 && body.inertia().data().isZero(0.0)) continue;
    const SE3 &oMi = data.oMi[static_cast<size_t>(i)];
    const Vector3d c = oMi.act(body.lever());
    const Vector3d w = ov_.col(i).tail<3>();
    const Vector3d c_dot = ov_.col(i).head<3>() + w.cross(c);
    Tb_.setZero();
    Tdb_.setZero();
    for (const pinocchio::JointIndex j : model.supports[static_cast<size_t>(i)]) {
      if (j == 0) continue;
      const int iv = model.idx_vs[j], n = model.nvs[j];
      for (int col = iv; col < iv + n; ++col) {
        const auto J = data.J.col(col);
        const auto dJ = data.dJ.col(col);
        Vector6d K, Kd;
        K.head<3>() = J.head<3>() + J.tail<3>().cross(c);
        K.tail<3>() = J.tail<3>();
        Kd.head<3>() = dJ.head<3>() + dJ.tail<3>().cross(c) + J.tail<3>().cross(c_dot);
        Kd.tail<3>() = dJ.tail<3>();
        for (Index a = 0; a < na_; ++a) {  // fixed-size columns: no dynamic outer product
          const double l = L_(col, a), ld = Ld_(col, a);
          Tb_.col(a) += K * l;
          Tdb_.col(a) += Kd * l + K * ld;
        }
      }
    }
    const Matrix3d &R = oMi.rotation();
    const Matrix3d Iw = R * body.inertia().matrix() * R.transpose();
    const double m = body.mass();
    const Matrix3d W = pinocchio::skew(w);
    for (Index a = 0; a < na_; ++a) {
      MTb_.col(a).head<3>() = m * Tb_.col(a).head<3>();
      MTb_.col(a).tail<3>() = Iw * Tb_.col(a).tail<3>();
      Gb_.col(a).head<3>() = m * Tdb_.col(a).head<3>();
      Gb_.col(a).tail<3>() = Iw * Tdb_.col(a).tail<3>() + W * MTb_.col(a).tail<3>();
    }
    I_.noalias() += Tb_.transpose().lazyProduct(MTb_);  // (na, 6) (6, na): small
    C_.noalias() += Tb_.transpose().lazyProduct(Gb_);
    g_.noalias() += Tb_.topRows<3>().transpose().lazyProduct(m * g);
  }
  I_ = 0.5 * (I_ + I_.transpose()).eval();
}

}  // namespace noc_kernel
