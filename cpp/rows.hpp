// noc._kernel: the closure rows of a chain (ClosureRows; rows.cpp, rows_kinds.cpp) and the
// rate of a point's Jacobian (forward.cpp); see kernel.hpp.
#pragma once

#include "common.hpp"

namespace noc_kernel {

// The closure rows of a chain, in the order of chain.closures and in the local convention of
// ClosedChain._evaluate (noc.model.equations: a point's or a weld's rows in c1 with the sign
// p2 - p1, the other kinds' local rows of noc.model.kinds, a coupling's row as it is; the
// public rows are these times the orthogonal row map W). ``spec`` is the tuple that
// noc.compiled.rows.rows_spec builds from the chain.
struct ClosureRows {
  ClosureRows(const Model &model, const bp::tuple &spec);
  Index size() const { return nc; }
  // The residual r (nc,) and Phi (nc, nv); computeJointJacobians(q) already done in data.
  void evaluate(const Model &model, Data &data, const VectorXd &q, VectorXd &r, MatrixXd &P);
  // Phi ddq + gamma (nc,) into e; forwardKinematics(q, dq, ddq) already done in data. With
  // world twists and accelerations (ov, oa: (6, njoints), [linear; angular] at the origin of
  // {0}, the kernel's world pass, data.oMi at q), the points' rows take them instead of
  // data.v and data.a (acceleration_points_world); the other rows read data.v, data.a.
  using Twists = Eigen::Matrix<double, 6, Eigen::Dynamic>;
  void acceleration(const Model &model, Data &data, const VectorXd &q, const VectorXd &dq,
                    const VectorXd &ddq, VectorXd &e, const Twists *ov = nullptr,
                    const Twists *oa = nullptr);
  void acceleration_points_world(const Data &data, const Twists &ov, const Twists &oa,
                                 VectorXd &e) const;

  Index nc = 0;
  std::vector<pinocchio::PointAnchorConstraintModel> points;
  std::vector<pinocchio::FrameAnchorConstraintModel> welds;
  std::vector<Index> point_rows, weld_rows;
  // A point's or a weld's Phi columns: those of the joints that support exactly one of its
  // two frames, with the sign +1 (frame 2's side) or -1 (frame 1's); the columns of common
  // ancestors vanish (rows.cpp).
  struct Columns {
    std::vector<Index> cols;
    std::vector<double> sign;
  };
  static Columns exclusive_columns(const Model &model, pinocchio::JointIndex j1,
                                   pinocchio::JointIndex j2);
  std::vector<Columns> point_cols, weld_cols;
  // The point and weld rows by hand (rows.cpp): the numbers of Pinocchio's anchor constraints'
  // calc and jacobian without what they compute besides (their 3x6 or 6x6 action matrices,
  // a weld's log6, the errors from a stale velocity): residual and Phi after
  // computeJointJacobians, the acceleration errors after forwardKinematics(q, dq, ddq).
  void evaluate_anchors(const Data &data, VectorXd &r, MatrixXd &P) const;
  void acceleration_anchors(const Data &data, VectorXd &e, bool with_points = true) const;
  // --- the other kinds and the couplings (rows.cpp) ---
  // A closure of kind revolute, prismatic, cylindrical, universal, planar or distance
  // (noc.model.kinds.KindRows): translation rows t . d (T, in c1) and rotation rows
  // n . (R b) (N in c1, B in c2), or the distance row L - |p2 - p1|; local rows.
  struct Kind {
    pinocchio::JointIndex j1, j2;
    SE3 M1, M2;
    Index row;
    MatrixXd T, N, B;  // (k, 3), (m, 3), (m, 3)
    bool distance;
    double length;
  };
  // A joint coupling (noc.model.kinds.CouplingRows): q1 - offset1 - poly(q2 - offset2), with
  // the polynomial's coefficients and those of its two derivatives (ascending powers);
  // iq2 = iv2 = -1 without joint2.
  struct Coupling {
    Index row, iq1, iv1, iq2, iv2;
    double offset1, offset2;
    VectorXd c, dc, ddc;
  };
  // Each keeps its closure from rows_spec's extras and returns its number of rows.
  Index add_kind(const Model &model, pinocchio::JointIndex j1, const SE3 &M1,
                 pinocchio::JointIndex j2, const SE3 &M2, Index row, const bp::tuple &extra);
  Index add_coupling(const Model &model, Index row, const bp::tuple &extra);
  void evaluate_kinds(const Model &model, Data &data, const VectorXd &q, VectorXd &r,
                      MatrixXd &P);
  void acceleration_kinds(const Model &model, const Data &data, const VectorXd &q,
                          const VectorXd &dq, const VectorXd &ddq, VectorXd &e) const;
  // (d/dt Phi along dq) L of the kinds' and couplings' local rows into their rows of W
  // (nc, na), L (nv, na) the complement; computeJointJacobiansTimeVariation(q, dq) done
  // (data.J, data.dJ, data.oMi, data.ov). The exact derivative of evaluate_kinds' rows
  // (noc.model.kinds.KindRows.jacobian_rate), for the joint-space model's L_dot.
  void rates_kinds(const Model &model, Data &data, const VectorXd &q, const VectorXd &dq,
                   const MatrixXd &L, MatrixXd &W) const;
  std::vector<Kind> kinds;
  std::vector<Coupling> couplings;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J1_, J2_;  // the frames' Jacobians (LWA)
  Eigen::Matrix<double, 3, Eigen::Dynamic> lin_, ang_;
};

// d/dt of the LOCAL_WORLD_ALIGNED Jacobian (6, nv) at the world point p moving with joint
// j's body, times s, added into D (forward.cpp); computeJointJacobiansTimeVariation done.
void add_point_rate(const Model &model, const Data &data, pinocchio::JointIndex j,
                    const Eigen::Vector3d &p, double s, Eigen::Ref<MatrixXd> D);

}  // namespace noc_kernel
