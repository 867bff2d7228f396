// noc._kernel: the compiled per-sample closed-chain dynamics of noc (shared declarations).
//
// One ChainKernel per chain (and per chain.model object), built by noc.dynamics.compiled.
// It references the caller's pin.Model (no copy) and keeps its own pin.Data, the closure rows
// (ClosureRows) and every work array. The Python layer validates the inputs and keeps the API
// and the errors; whatever the Python path would not accept at once, the kernel hands back by
// throwing KernelFallback, and the call then reruns on the Python path.
//
// Files: rows.cpp (the closure rows: residual, Phi, acceleration), completion.cpp (Newton and
// the tracking of noc.model.tracking), inverse.cpp (the complement and inverse dynamics),
// module.cpp (the Boost.Python bindings). Further algorithms add their own .cpp file, their
// members in their own section of ChainKernel below, and their .def lines in module.cpp.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <pinocchio/constraints.hpp>
#include <pinocchio/multibody.hpp>

namespace noc_kernel {

namespace bp = boost::python;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using pinocchio::Data;
using pinocchio::Model;
using pinocchio::SE3;

// A reason to hand the call back to the Python path (which reports it or handles it).
struct KernelFallback : std::runtime_error {
  using std::runtime_error::runtime_error;
};

constexpr double kContraction = 0.5;                     // tracking.CONTRACTION
constexpr double kFloor = 1e-9;                          // tracking._FLOOR
constexpr double kMinFraction = 5.9604644775390625e-08;  // tracking.MIN_FRACTION = 2^-24
constexpr int kMaxSteps = 10000;                         // tracking.MAX_STEPS
constexpr double kFirstStep = 0.05;                      // tracking.FIRST_STEP
constexpr double kPolished = 1e-15;                      // newton._POLISHED
constexpr double kNormalMax = 1e3;                       // _linalg.NORMAL_MAX
constexpr double kConsistency = 1e-8;                    // sample.rates.CONSISTENCY

inline double norm1(const MatrixXd &A) { return A.cwiseAbs().colwise().sum().maxCoeff(); }

inline std::vector<Index> indices(const VectorXd &v) {
  std::vector<Index> out(static_cast<size_t>(v.size()));
  for (Index i = 0; i < v.size(); ++i) out[static_cast<size_t>(i)] = static_cast<Index>(v[i]);
  return out;
}

inline SE3 placement(const MatrixXd &M, Index row) {
  return SE3(M.block<3, 3>(row, 0), M.block<3, 1>(row, 3));
}

// The closure rows of a chain, in the order of chain.closures and with the public sign
// conventions of noc.model.equations and noc.model.kinds. ``spec`` is the tuple that
// noc.dynamics.compiled.rows_spec builds from the chain.
struct ClosureRows {
  ClosureRows(const Model &model, const bp::tuple &spec);
  Index size() const { return nc; }
  // The residual r (nc,) and Phi (nc, nv); computeJointJacobians(q) already done in data.
  void evaluate(const Model &model, Data &data, const VectorXd &q, VectorXd &r, MatrixXd &P);
  // Phi ddq + gamma (nc,) into e; forwardKinematics(q, dq, ddq) already done in data.
  void acceleration(const Model &model, Data &data, const VectorXd &q, const VectorXd &dq,
                    const VectorXd &ddq, VectorXd &e);

  Index nc = 0;
  std::vector<pinocchio::PointAnchorConstraintModel> points;
  std::vector<pinocchio::PointAnchorConstraintData> point_datas;
  std::vector<pinocchio::FrameAnchorConstraintModel> welds;
  std::vector<pinocchio::FrameAnchorConstraintData> weld_datas;
  std::vector<Index> point_rows, weld_rows;
  // --- the other kinds and the couplings (rows.cpp) ---
};

struct ChainKernel {
  // model: the chain's pin.Model (referenced, not copied); rows: see ClosureRows;
  // idx_a, idx_u: velocity indices; idx_qa: configuration indices of the actuated joints;
  // mode_rows: the rows of Phi whose block of Phi_u decides the mode (tracking.signature).
  ChainKernel(bp::object model, const bp::tuple &rows, const VectorXd &idx_a,
              const VectorXd &idx_u, const VectorXd &idx_qa, const VectorXd &mode_rows,
              double tol, int max_iter, double near_singular);

  Index nq() const { return model.nq; }

  // --- completion.cpp: the closure pass, Newton and the tracking ---
  // r_, P_ at q: one computeJointJacobians and the closure rows.
  void evaluate(const VectorXd &q, VectorXd &r, MatrixXd &P);
  void split(const MatrixXd &P);     // Pu_, Pa_ from P
  int signature(const MatrixXd &P);  // the sign of det of the mode block of Phi_u
  bool tangent(const MatrixXd &P);   // X_ = Phi_u^-1 Phi_a; false if singular
  bool newton(const VectorXd &qa, VectorXd &q);
  void step_into(VectorXd &dv);
  void follow(const VectorXd &qa, bool first, bool known);
  bool closes(const VectorXd &q);
  VectorXd last_q() const { return q_; }

  // --- inverse.cpp: the complement and inverse dynamics (method fast) ---
  // inv_ (nu, nc) a left inverse of Phi_u at P_ with the condition checks; X_ = inv_ Phi_a.
  void factor();
  // dq_, ddq_ from dqa, ddqa at the factored q_ (one forwardKinematics(q_, dq_, ddq_)).
  void rates(const VectorXd &dqa, const VectorXd &ddqa);
  void inverse_at(const VectorXd &dqa, const VectorXd &ddqa, Eigen::Ref<VectorXd> tau);
  VectorXd inverse_closed(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa);
  MatrixXd inverse_closed_batch(const MatrixXd &Q, const MatrixXd &DQA, const MatrixXd &DDQA,
                                double accepted);
  MatrixXd inverse_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                          const MatrixXd &DDQA, bool first);
  VectorXd inverse_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                        const VectorXd &ddqa, bool first);
  VectorXd inverse_closed_checked(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                                  double accepted);

  // --- shared state ---
  bp::object model_obj;  // the caller's pin.Model, kept alive: no copy, its edits seen
  const Model &model;
  Data data;
  ClosureRows rows;
  std::vector<Index> ia_, iu_, iqa_, mode_rows_;
  double tol_;
  int max_iter_;
  double near_;
  Index nv_ = 0, na_ = 0, nu_ = 0, nc_ = 0;
  VectorXd r_, r_new_, dv_, dq_, ddq_, e_, q_, q_pred_, q_new_, q_try_;
  MatrixXd P_, P_new_, Pu_, Pa_, Pm_, inv_, X_;
  bool have_x_ = false;
  int sig_ = 0;

  // --- forward dynamics and the joint-space model (forward.cpp) ---

  // --- idle coordinates and redundant actuation (hybrid.cpp) ---

  // --- method noc, the regressor and the threads (noc_method.cpp, regressor.cpp) ---

  // --- the lean one-sample entries (lean.cpp, by the packaging and speed work) ---
  // One sample at a closed form's q (nq,) that Python did not check: sizes and finiteness
  // checked here, a residual above ``accepted`` handed back. tau_a (na,).
  VectorXd inverse_lean(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                        double accepted);
};

}  // namespace noc_kernel
