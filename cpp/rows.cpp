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
  for (const auto &m : points) point_datas.push_back(m.createData());
  for (const auto &m : welds) weld_datas.push_back(m.createData());
  nc = row;
  J1_.setZero(6, model.nv);
  J2_.setZero(6, model.nv);
  lin_.setZero(3, model.nv);
  ang_.setZero(3, model.nv);
}

void ClosureRows::evaluate(const Model &model, Data &data, const VectorXd &q,
                           VectorXd &r, MatrixXd &P) {
  P.setZero();  // the anchors write the columns of their joints' support only
  for (size_t i = 0; i < points.size(); ++i) {
    auto &cd = point_datas[i];
    points[i].calc(model, data, cd);
    points[i].jacobian(model, data, cd, P.middleRows(point_rows[i], 3));
    r.segment<3>(point_rows[i]) = cd.constraint_position_error;
  }
  for (size_t i = 0; i < welds.size(); ++i) {
    auto &cd = weld_datas[i];
    welds[i].calc(model, data, cd);
    welds[i].jacobian(model, data, cd, P.middleRows(weld_rows[i], 6));
    r.segment<3>(weld_rows[i]) = cd.c1Mc2.translation();
    r.segment<3>(weld_rows[i] + 3) = pinocchio::log3(cd.c1Mc2.rotation());
  }
  evaluate_kinds(model, data, q, r, P);
}

void ClosureRows::acceleration(const Model &model, Data &data, const VectorXd &q,
                               const VectorXd &dq, const VectorXd &ddq, VectorXd &e) {
  for (size_t i = 0; i < points.size(); ++i) {
    points[i].calc(model, data, point_datas[i]);
    e.segment<3>(point_rows[i]) = point_datas[i].constraint_acceleration_error;
  }
  for (size_t i = 0; i < welds.size(); ++i) {
    welds[i].calc(model, data, weld_datas[i]);
    e.segment<6>(weld_rows[i]) = weld_datas[i].constraint_acceleration_error;
  }
  acceleration_kinds(model, data, q, dq, ddq, e);
}

}  // namespace noc_kernel
