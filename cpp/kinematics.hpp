// noc._kernel: the closure pass's kinematics by hand (HandKinematics, kinematics.cpp): what
// computeJointJacobians(model, data, q) leaves in data.oMi and data.J, written out for the
// joints whose placement is a rotation about or a translation along a fixed axis, or a
// quaternion (see kinematics.cpp), without the joint-variant dispatch and the joint data.
#pragma once

#include "common.hpp"

namespace noc_kernel {

struct HandKinematics {
  // What a model allows: ok() is false where a joint is of another type (planar, composite,
  // mimic, helical, universal, spherical ZYX, ellipsoid, ...); run() then calls Pinocchio.
  explicit HandKinematics(const Model &model);
  bool ok() const { return ok_; }
  // data.oMi[i] (i >= 1) and the columns of data.J at q (nq,, normalised where the joints
  // need it), the world placements and world Jacobian columns oMi S of computeJointJacobians
  // to rounding. Only these: data.liMi and the joints' own data are left as they were. The
  // joint placements are read from the model at each call (edits to them are seen).
  void run(const Model &model, Data &data, const VectorXd &q) const;

  // A joint's motion: kRevolute (an angle), kUnbounded (cos, sin), kPrismatic (a length),
  // about or along an axis; kSpherical (a quaternion x, y, z, w), kFreeFlyer (a translation
  // and a quaternion), kTranslation (a vector), in the joint's frame.
  enum Kind { kRevolute, kUnbounded, kPrismatic, kSpherical, kFreeFlyer, kTranslation };
  struct Joint {
    Kind kind;
    int k;                 // the axis's index where it is +- a frame axis, -1 otherwise
    double sign;           // +1, or -1 where the axis is -e_k
    Eigen::Vector3d axis;  // unit, in the joint's frame
    Index iq, iv;
    size_t parent;
  };
  std::vector<Joint> joints;  // joints[i - 1] is model joint i

 private:
  bool ok_ = false;
};

}  // namespace noc_kernel
