// The closure rows of a chain (ClosureRows): points and welds by Pinocchio 4's anchor
// constraints, rows in the closure's frame c1 with the sign p2 - p1 (noc.model.equations);
// a weld's residual is [c1Mc2.translation; log3(c1Mc2.rotation)].
#include "kernel.hpp"

#include <pinocchio/spatial/explog.hpp>

namespace noc_kernel {

// spec = (closures (K, 3): weld flag, joint1, joint2; placements (8 K, 4): the homogeneous
// placements of c1 in joint1 and c2 in joint2), as noc.dynamics.compiled.rows_spec builds it.
ClosureRows::ClosureRows(const Model &model, const bp::tuple &spec) {
  const MatrixXd closures = bp::extract<MatrixXd>(spec[0]);
  const MatrixXd placements = bp::extract<MatrixXd>(spec[1]);
  Index row = 0;
  for (Index k = 0; k < closures.rows(); ++k) {
    const bool weld = closures(k, 0) != 0.0;
    const auto j1 = static_cast<pinocchio::JointIndex>(closures(k, 1));
    const auto j2 = static_cast<pinocchio::JointIndex>(closures(k, 2));
    const SE3 M1 = placement(placements, 8 * k), M2 = placement(placements, 8 * k + 4);
    if (weld) {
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
}

void ClosureRows::evaluate(const Model &model, Data &data, const VectorXd & /*q*/,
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
}

void ClosureRows::acceleration(const Model &model, Data &data, const VectorXd & /*q*/,
                               const VectorXd & /*dq*/, const VectorXd & /*ddq*/,
                               VectorXd &e) {
  for (size_t i = 0; i < points.size(); ++i) {
    points[i].calc(model, data, point_datas[i]);
    e.segment<3>(point_rows[i]) = point_datas[i].constraint_acceleration_error;
  }
  for (size_t i = 0; i < welds.size(); ++i) {
    welds[i].calc(model, data, weld_datas[i]);
    e.segment<6>(weld_rows[i]) = weld_datas[i].constraint_acceleration_error;
  }
}

}  // namespace noc_kernel
