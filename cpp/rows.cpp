// The closure rows of a chain (ClosureRows): points and welds by Pinocchio 4's anchor
// constraints, rows in the closure's frame c1 with the sign p2 - p1 (noc.model.equations);
// a weld's residual is [c1Mc2.translation; log3(c1Mc2.rotation)]. The other kinds and the
// joint couplings are in rows_kinds.cpp (the local rows of noc.model.kinds).
#include "kernel.hpp"

#include <pinocchio/spatial/explog.hpp>

namespace noc_kernel {

// spec = (closures (K, 3): kind code (0 point, 1 weld, 2 another kind, 3 a joint coupling),
// joint1, joint2; placements (8 K, 4): the homogeneous placements of c1 in joint1 and c2 in
// joint2; extras: K tuples, what a kind or a coupling keeps per chain, see add_kind and
// add_coupling), as noc.compiled.rows.rows_spec builds it.
ClosureRows::ClosureRows(const Model &model, const bp::tuple &spec) {
  const MatrixXd closures = bp::extract<MatrixXd>(spec[0]);
  const MatrixXd placements = bp::extract<MatrixXd>(spec[1]);
  const bp::tuple extras = bp::len(spec) > 2 ? bp::tuple(spec[2]) : bp::tuple();
  const Index K = closures.rows();
  if ((K && closures.cols() != 3) || placements.rows() != 8 * K ||
      (K && placements.cols() != 4) || (bp::len(spec) > 2 && bp::len(extras) != K))
    throw std::invalid_argument("the closure rows' spec has the wrong shapes");
  Index row = 0;
  for (Index k = 0; k < K; ++k) {
    const double kind = closures(k, 0), jj1 = closures(k, 1), jj2 = closures(k, 2);
    // checked as doubles: a cast of a NaN or of a value out of range is undefined
    if (!(kind == 0.0 || kind == 1.0 || kind == 2.0 || kind == 3.0))
      throw std::invalid_argument("an unknown closure kind code");
    const int code = static_cast<int>(kind);
    if (!(jj1 >= 0 && jj1 < model.njoints && jj2 >= 0 && jj2 < model.njoints))
      throw std::invalid_argument("a closure's joint is not in the model");
    const auto j1 = static_cast<pinocchio::JointIndex>(jj1);
    const auto j2 = static_cast<pinocchio::JointIndex>(jj2);
    const SE3 M1 = placement(placements, 8 * k), M2 = placement(placements, 8 * k + 4);
    if (code == 2 || code == 3) {
      if (bp::len(spec) <= 2) throw std::invalid_argument("a kind's rows need their extras");
      const bp::tuple extra(extras[k]);
      row += code == 2 ? add_kind(model, j1, M1, j2, M2, row, extra)
                       : add_coupling(model, row, extra);
      continue;
    }
    if (code == 1) {
      welds.emplace_back(model, j1, M1, j2, M2);
      weld_rows.push_back(row);
      row += 6;
    } else {
      points.emplace_back(model, j1, M1, j2, M2);
      point_rows.push_back(row);
      row += 3;
    }
  }
  for (const auto &m : points) point_cols.push_back(exclusive_columns(model, m.joint1_id,
                                                                    m.joint2_id));
  for (const auto &m : welds) weld_cols.push_back(exclusive_columns(model, m.joint1_id,
                                                                  m.joint2_id));
  nc = row;
  J1_.setZero(6, model.nv);
  J2_.setZero(6, model.nv);
  lin_.setZero(3, model.nv);
  ang_.setZero(3, model.nv);
}

void ClosureRows::evaluate(const Model &model, Data &data, const VectorXd &q,
                           VectorXd &r, MatrixXd &P) {
  P.setZero();  // the rows write the columns of their joints' support only
  evaluate_anchors(data, r, P);
  evaluate_kinds(model, data, q, r, P);
}

void ClosureRows::acceleration(const Model &model, Data &data, const VectorXd &q,
                               const VectorXd &dq, const VectorXd &ddq, VectorXd &e,
                               const Twists *ov, const Twists *oa) {
  if (ov && oa) acceleration_points_world(data, *ov, *oa, e);
  acceleration_anchors(data, e, !(ov && oa));
  acceleration_kinds(model, data, q, dq, ddq, e);
}

// The columns of the joints on exactly one of the two paths from the root to j1 and j2.
ClosureRows::Columns ClosureRows::exclusive_columns(const Model &model,
                                                    pinocchio::JointIndex j1,
                                                    pinocchio::JointIndex j2) {
  std::vector<int> side(static_cast<size_t>(model.nv), 0);
  auto mark = [&](pinocchio::JointIndex joint, int sign) {
    for (const auto j : model.supports[joint]) {
      if (j == 0) continue;
      const auto &jm = model.joints[j];
      for (int c = 0; c < jm.nv(); ++c) side[static_cast<size_t>(jm.idx_v() + c)] += sign;
    }
  };
  mark(j1, -1);
  mark(j2, 1);
  Columns out;
  for (Index c = 0; c < model.nv; ++c)
    if (side[static_cast<size_t>(c)] != 0) {
      out.cols.push_back(c);
      out.sign.push_back(static_cast<double>(side[static_cast<size_t>(c)]));
    }
  return out;
}

// The frames c1 and c2 of an anchor in the world: oMi of each joint (the universe: identity)
// times its placement.
template <class Anchor>
static inline void frames(const Data &data, const Anchor &m, SE3 &c1, SE3 &c2) {
  c1 = m.joint1_id > 0 ? data.oMi[m.joint1_id] * m.joint1_placement : m.joint1_placement;
  c2 = m.joint2_id > 0 ? data.oMi[m.joint2_id] * m.joint2_placement : m.joint2_placement;
}

// A point: r = R1^T (p2 - p1) (c1Mc2's translation), and Phi = R1^T (J2 - J1) with J_k the
// world velocity Jacobian of a point at p2 carried by joint k's side: a column of data.J is
// the world twist (v, w) at the origin, whose point at p2 moves with v + w x p2. This is the
// anchor's jacobian rewritten: its frame-1 term -R1^T (v + w x p1) - (R1^T w) x e, with
// R1 e = p2 - p1, is -R1^T (v + w x p2), and its frame-2 term R12 R2^T (v + w x p2) is
// R1^T (v + w x p2). A weld: r = [c1Mc2's translation; log3(c1Mc2's rotation)] and each
// exclusive column +-oMc1.actInv(J col), as the frame anchor's jacobian.
void ClosureRows::evaluate_anchors(const Data &data, VectorXd &r, MatrixXd &P) const {
  SE3 c1, c2;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto &m = points[i];  // c1 in the world, and c2's origin only
    c1 = m.joint1_id > 0 ? data.oMi[m.joint1_id] * m.joint1_placement : m.joint1_placement;
    const Eigen::Vector3d p2 = m.joint2_id > 0 ? data.oMi[m.joint2_id].act(
        m.joint2_placement.translation()) : m.joint2_placement.translation();
    const Eigen::Matrix3d R1t = c1.rotation().transpose();
    const Index row = point_rows[i];
    r.segment<3>(row).noalias() = R1t * (p2 - c1.translation());
    const Columns &pc = point_cols[i];
    for (size_t k = 0; k < pc.cols.size(); ++k) {
      const auto J = data.J.col(pc.cols[k]);
      const Eigen::Vector3d u = J.head<3>() + J.tail<3>().cross(p2);
      P.block<3, 1>(row, pc.cols[k]).noalias() = pc.sign[k] * (R1t * u);
    }
  }
  for (size_t i = 0; i < welds.size(); ++i) {
    frames(data, welds[i], c1, c2);
    const Eigen::Matrix3d R1t = c1.rotation().transpose();
    const Eigen::Vector3d p1 = c1.translation();
    const Index row = weld_rows[i];
    r.segment<3>(row).noalias() = R1t * (c2.translation() - p1);
    const Eigen::Matrix3d R12 = R1t * c2.rotation();
    r.segment<3>(row + 3) = pinocchio::log3(R12);
    const Columns &wc = weld_cols[i];
    for (size_t k = 0; k < wc.cols.size(); ++k) {
      const auto J = data.J.col(wc.cols[k]);
      const Eigen::Vector3d w = J.tail<3>();
      const Eigen::Vector3d u = J.head<3>() + w.cross(p1);
      P.block<3, 1>(row, wc.cols[k]).noalias() = wc.sign[k] * (R1t * u);
      P.block<3, 1>(row + 3, wc.cols[k]).noalias() = wc.sign[k] * (R1t * w);
    }
  }
}

// The anchors' acceleration errors (Phi ddq + gamma in c1, their desired terms zero), from
// the joints' local velocities and accelerations of forwardKinematics(q, dq, ddq): a point's
// by the point anchor's formula, a weld's af2 in c1 - af1 + (vf2 in c1 - vf1) x (vf2 in c1).
void ClosureRows::acceleration_anchors(const Data &data, VectorXd &e, bool with_points) const {
  using pinocchio::Motion;
  SE3 c1, c2;
  for (size_t i = 0; with_points && i < points.size(); ++i) {
    const auto &m = points[i];
    frames(data, m, c1, c2);
    const Eigen::Matrix3d R12 = c1.rotation().transpose() * c2.rotation();
    const Eigen::Vector3d pe = c1.rotation().transpose() * (c2.translation() - c1.translation());
    const Motion vf1 = m.joint1_placement.actInv(data.v[m.joint1_id]);
    const Motion vf2 = m.joint2_placement.actInv(data.v[m.joint2_id]);
    const Motion af1 = m.joint1_placement.actInv(data.a[m.joint1_id]);
    const Motion af2 = m.joint2_placement.actInv(data.a[m.joint2_id]);
    const Eigen::Vector3d w1 = vf1.angular();
    const Eigen::Vector3d rel = R12 * vf2.linear() - vf1.linear();
    Eigen::Vector3d acc = R12 * (af2.linear() + vf2.angular().cross(vf2.linear())) -
                          (af1.linear() + w1.cross(vf1.linear()));
    acc -= af1.angular().cross(pe);
    acc += w1.cross(w1.cross(pe));
    acc -= 2.0 * w1.cross(rel);
    e.segment<3>(point_rows[i]) = acc;
  }
  for (size_t i = 0; i < welds.size(); ++i) {
    const auto &m = welds[i];
    frames(data, m, c1, c2);
    const SE3 c1Mc2 = c1.actInv(c2);
    const Motion vf1 = m.joint1_placement.actInv(data.v[m.joint1_id]);
    const Motion vf2 = c1Mc2.act(m.joint2_placement.actInv(data.v[m.joint2_id]));
    const Motion af1 = m.joint1_placement.actInv(data.a[m.joint1_id]);
    const Motion af2 = c1Mc2.act(m.joint2_placement.actInv(data.a[m.joint2_id]));
    const Motion rel = vf2 - vf1;
    e.segment<6>(weld_rows[i]) = (af2 - af1 + rel.cross(vf2)).toVector();
  }
}

// A point's acceleration row from the world twists and accelerations of its two bodies:
// with p1, p2 the origins of c1, c2 in {0}, d = p2 - p1 and w1, alpha1 body 1's angular
// velocity and acceleration, the row r = R1^T d has
//   r'' = R1^T (d'' - 2 w1 x d' - alpha1 x d + w1 x (w1 x d)),
// where a point p of a body of twist [v_o; w] and acceleration [a_o; alpha] (at the origin)
// moves with p' = v_o + w x p and p'' = a_o + alpha x p + w x p'. The same numbers as the
// point anchor's formula from data.v and data.a (to rounding; tests/noc/kernel).
void ClosureRows::acceleration_points_world(const Data &data, const Twists &ov, const Twists &oa,
                                            VectorXd &e) const {
  using Eigen::Vector3d;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto &m = points[i];
    const auto j1 = static_cast<Index>(m.joint1_id), j2 = static_cast<Index>(m.joint2_id);
    const Vector3d p1 = j1 > 0 ? data.oMi[m.joint1_id].act(m.joint1_placement.translation())
                               : m.joint1_placement.translation();
    const Vector3d p2 = j2 > 0 ? data.oMi[m.joint2_id].act(m.joint2_placement.translation())
                               : m.joint2_placement.translation();
    const Vector3d w1 = ov.col(j1).tail<3>(), w2 = ov.col(j2).tail<3>();
    const Vector3d al1 = oa.col(j1).tail<3>(), al2 = oa.col(j2).tail<3>();
    const Vector3d dp1 = ov.col(j1).head<3>() + w1.cross(p1);
    const Vector3d dp2 = ov.col(j2).head<3>() + w2.cross(p2);
    const Vector3d ddp1 = oa.col(j1).head<3>() + al1.cross(p1) + w1.cross(dp1);
    const Vector3d ddp2 = oa.col(j2).head<3>() + al2.cross(p2) + w2.cross(dp2);
    const Vector3d d = p2 - p1, dd = dp2 - dp1;
    const Vector3d world = ddp2 - ddp1 - 2.0 * w1.cross(dd) - al1.cross(d) + w1.cross(w1.cross(d));
    const Vector3d body = j1 > 0 ? Vector3d(data.oMi[m.joint1_id].rotation().transpose() * world)
                                 : world;
    e.segment<3>(point_rows[i]).noalias() = m.joint1_placement.rotation().transpose() * body;
  }
}

}  // namespace noc_kernel
