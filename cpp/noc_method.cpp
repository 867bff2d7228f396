// Method noc (the paper's literal eq. 30) for ChainKernel: the tree's joint forces as
// K^T (M t_dot + Omega M t - w_g), body by body, instead of rnea.
#include "kernel.hpp"

#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

namespace noc_kernel {

// K^T (M t_dot + Omega M t - w_g) at q_, dq_, ddq_ (nv,), as noc.sample.bodies does it:
// per body that carries mass, at its centre of mass in {B} (LOCAL_WORLD_ALIGNED),
// f = m (c_ddot - g) and n = I_w omega_dot + omega x (I_w omega), mapped on the joints by
// the transpose of the centre of mass's Jacobian K_i. Only the columns of the joints that
// support the body are nonzero in K_i, so the sum runs over those.
const VectorXd &ChainKernel::literal_tree() {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  // K's columns at q_ ({B}'s origin, world frame) and the twists and their rates at
  // (q_, dq_, ddq_): rates() ran its forward kinematics with ddq_u still zero
  pinocchio::computeJointJacobians(model, data, q_);
  pinocchio::forwardKinematics(model, data, q_, dq_, ddq_);
  tree_lit_.setZero(nv_);
  const Vector3d g = model.gravity.linear();
  Eigen::Matrix<double, 6, 1> wrench;
  for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints);
       ++i) {
    const pinocchio::Inertia &body = model.inertias[i];
    // a body without mass or inertia adds nothing (noc.sample.bodies skips it too)
    if (body.mass() == 0.0 && body.inertia().data().isZero(0.0)) continue;
    const SE3 &oMi = data.oMi[i];
    const pinocchio::Motion &v = data.v[i];  // the body's twist, in its joint frame
    const pinocchio::Motion &a = data.a[i];  // its spatial acceleration, same frame
    const Vector3d &c = body.lever();
    // the centre of mass's velocity and classical acceleration, in the joint frame
    const Vector3d vc = v.linear() + v.angular().cross(c);
    const Vector3d ac = a.linear() + a.angular().cross(c) + v.angular().cross(vc);
    const Matrix3d &R = oMi.rotation();
    const Vector3d w = R * v.angular();
    const Vector3d wd = R * a.angular();  // the spatial and classical omega_dot agree
    const Matrix3d Iw = R * body.inertia().matrix() * R.transpose();
    const Vector3d f = body.mass() * (R * ac - g);
    const Vector3d n = Iw * wd + w.cross(Iw * w);
    // K_i^T [f; n] = J_i^T [f; n + c_w x f], J_i the joint's Jacobian at {B}'s origin
    const Vector3d cw = oMi.act(c);
    wrench.head<3>() = f;
    wrench.tail<3>() = n + cw.cross(f);
    for (const pinocchio::JointIndex j : model.supports[i]) {
      if (j == 0) continue;  // the universe moves nothing
      const int iv = model.idx_vs[j], nvj = model.nvs[j];
      tree_lit_.segment(iv, nvj).noalias() += data.J.middleCols(iv, nvj).transpose() * wrench;
    }
  }
  return tree_lit_;
}

}  // namespace noc_kernel
