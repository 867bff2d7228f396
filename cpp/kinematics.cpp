// The closure pass's kinematics by hand (issue 26, speed): data.oMi and data.J at q for the
// joints of a fixed axis and the quaternion joints, as computeJointJacobians leaves them.
//
// Joint i of parent p, with placement M in its parent and A, b the rotation and origin of
// its frame before the motion, A = R_p M.R and b = R_p M.t + t_p (the universe: R_p = I,
// t_p = 0), the world placement oMi = (R, t) and the world columns oMi S are:
//   revolute about the unit a (angle th, or cos and sin for an unbounded joint), with
//   w = A a: R = A Rot(a, th) = c A + s [w]x A + (1 - c) w a^T, t = b, column [t x w; w]
//   (Rodrigues' formula carried by A: A [a]x = [A a]x A for a rotation A); about a frame
//   axis e_k, R's columns i, j (k, i, j cyclic) are c A_i + s A_j and c A_j - s A_i (an
//   unaligned joint about -e_k, as URDF axes often are, is the same with -th);
//   prismatic along a (length d), with e = A a: R = A, t = b + d e, column [e; 0];
//   spherical (quaternion Q): R = A R(Q), t = b, columns [t x R_m; R_m], m = 0, 1, 2;
//   translation (vector x): R = A, t = b + A x, columns [R_m; 0];
//   free flyer (x, Q): R = A R(Q), t = b + A x, columns [R_m; 0] then [t x R_m; R_m].
// The motion subspace of each is in its own (moved) frame, as Pinocchio's; a revolute
// joint's axis is fixed by its own rotation, so R a = A a. The tests compare every joint
// type with computeJointJacobians (tests/noc/kernel/test_hand_kinematics.py).
#include "kinematics.hpp"

#include <cmath>

#include <pinocchio/algorithm/jacobian.hpp>

namespace noc_kernel {

namespace {

// The joint types of a fixed axis: (shortname, kind, frame axis or -1).
struct Named {
  const char *name;
  HandKinematics::Kind kind;
  int k;
};
const Named kNamed[] = {
    {"JointModelRX", HandKinematics::kRevolute, 0},
    {"JointModelRY", HandKinematics::kRevolute, 1},
    {"JointModelRZ", HandKinematics::kRevolute, 2},
    {"JointModelRevoluteUnaligned", HandKinematics::kRevolute, -1},
    {"JointModelRUBX", HandKinematics::kUnbounded, 0},
    {"JointModelRUBY", HandKinematics::kUnbounded, 1},
    {"JointModelRUBZ", HandKinematics::kUnbounded, 2},
    {"JointModelRevoluteUnboundedUnaligned", HandKinematics::kUnbounded, -1},
    {"JointModelPX", HandKinematics::kPrismatic, 0},
    {"JointModelPY", HandKinematics::kPrismatic, 1},
    {"JointModelPZ", HandKinematics::kPrismatic, 2},
    {"JointModelPrismaticUnaligned", HandKinematics::kPrismatic, -1},
    {"JointModelSpherical", HandKinematics::kSpherical, -1},
    {"JointModelFreeFlyer", HandKinematics::kFreeFlyer, -1},
    {"JointModelTranslation", HandKinematics::kTranslation, -1},
};

// The axis of an unaligned joint of type T (its model's member), unit.
template <class T>
Eigen::Vector3d axis_of(const pinocchio::JointModel &jm) {
  return boost::get<T>(jm.toVariant()).axis;
}

}  // namespace

HandKinematics::HandKinematics(const Model &model) {
  ok_ = model.njoints > 1;
  for (int i = 1; i < model.njoints && ok_; ++i) {
    const pinocchio::JointModel &jm = model.joints[static_cast<size_t>(i)];
    const std::string name = jm.shortname();
    const Named *found = nullptr;
    for (const Named &n : kNamed)
      if (name == n.name) found = &n;
    if (!found) {
      ok_ = false;
      break;
    }
    Joint j{found->kind, found->k, 1.0, Eigen::Vector3d::Zero(), jm.idx_q(), jm.idx_v(),
            static_cast<size_t>(model.parents[static_cast<size_t>(i)])};
    if (j.k >= 0) {
      j.axis[j.k] = 1.0;
    } else if (name == "JointModelRevoluteUnaligned") {
      j.axis = axis_of<pinocchio::JointModelRevoluteUnaligned>(jm);
    } else if (name == "JointModelRevoluteUnboundedUnaligned") {
      j.axis = axis_of<pinocchio::JointModelRevoluteUnboundedUnaligned>(jm);
    } else if (name == "JointModelPrismaticUnaligned") {
      j.axis = axis_of<pinocchio::JointModelPrismaticUnaligned>(jm);
    }
    for (int k = 0; k < 3 && j.k < 0; ++k)  // exactly +- e_k: the aligned formulas
      if (std::abs(j.axis[k]) == 1.0 && j.axis[(k + 1) % 3] == 0.0 && j.axis[(k + 2) % 3] == 0.0) {
        j.k = k;
        j.sign = j.axis[k];
      }
    joints.push_back(j);
  }
  if (!ok_) joints.clear();
}

void HandKinematics::run(const Model &model, Data &data, const VectorXd &q) const {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  if (!ok_) {
    pinocchio::computeJointJacobians(model, data, q);
    return;
  }
  Matrix3d A;
  Vector3d b;
  for (size_t n = 0; n < joints.size(); ++n) {
    const Joint &j = joints[n];
    const SE3 &M = model.jointPlacements[n + 1];
    if (j.parent == 0) {
      A = M.rotation();
      b = M.translation();
    } else {
      const SE3 &Op = data.oMi[j.parent];
      A.noalias() = Op.rotation() * M.rotation();
      b.noalias() = Op.rotation() * M.translation();
      b += Op.translation();
    }
    SE3 &O = data.oMi[n + 1];
    Matrix3d &R = O.rotation();
    Vector3d &t = O.translation();
    auto J = data.J.middleCols<1>(j.iv);
    switch (j.kind) {
      case kRevolute:
      case kUnbounded: {
        double c, s;
        if (j.kind == kRevolute) {
          c = std::cos(q[j.iq]);
          s = j.sign * std::sin(q[j.iq]);
        } else {
          c = q[j.iq];
          s = j.sign * q[j.iq + 1];
        }
        Vector3d w;
        if (j.k >= 0) {
          const int k = j.k, a = (k + 1) % 3, e = (k + 2) % 3;
          R.col(k) = A.col(k);
          w = j.sign * A.col(k);
          R.col(a) = c * A.col(a) + s * A.col(e);
          R.col(e) = c * A.col(e) - s * A.col(a);
        } else {
          w.noalias() = A * j.axis;
          for (int m = 0; m < 3; ++m)
            R.col(m) = c * A.col(m) + s * w.cross(A.col(m)) + ((1.0 - c) * j.axis[m]) * w;
        }
        t = b;
        J.topRows<3>() = b.cross(w);
        J.bottomRows<3>() = w;
        break;
      }
      case kPrismatic: {
        Vector3d e;
        if (j.k >= 0)
          e = j.sign * A.col(j.k);
        else
          e.noalias() = A * j.axis;
        R = A;
        t = b + q[j.iq] * e;
        J.topRows<3>() = e;
        J.bottomRows<3>().setZero();
        break;
      }
      case kTranslation: {
        R = A;
        t = b;
        t.noalias() += A * q.segment<3>(j.iq);
        data.J.middleCols<3>(j.iv).topRows<3>() = A;
        data.J.middleCols<3>(j.iv).bottomRows<3>().setZero();
        break;
      }
      case kSpherical:
      case kFreeFlyer: {
        const Index iquat = j.kind == kSpherical ? j.iq : j.iq + 3;
        const Eigen::Map<const Eigen::Quaterniond> quat(q.data() + iquat);
        R.noalias() = A * quat.toRotationMatrix();
        t = b;
        Index iv = j.iv;
        if (j.kind == kFreeFlyer) {
          t.noalias() += A * q.segment<3>(j.iq);
          data.J.middleCols<3>(iv).topRows<3>() = R;
          data.J.middleCols<3>(iv).bottomRows<3>().setZero();
          iv += 3;
        }
        for (int m = 0; m < 3; ++m) {
          data.J.col(iv + m).head<3>() = t.cross(R.col(m));
          data.J.col(iv + m).tail<3>() = R.col(m);
        }
        break;
      }
    }
  }
}

}  // namespace noc_kernel
