// The Boost.Python module noc._kernel and the ChainKernel constructor.
#include "kernel.hpp"

namespace noc_kernel {

ChainKernel::ChainKernel(bp::object model_, const bp::tuple &rows_, const VectorXd &idx_a,
                         const VectorXd &idx_u, const VectorXd &idx_qa,
                         const VectorXd &mode_rows, double tol, int max_iter,
                         double near_singular, const bp::tuple &hybrid)
    : model_obj(model_), model(bp::extract<const Model &>(model_obj)()), data(model),
      hand_(model), hand_on_(hand_.ok()), rows(model, rows_), ia_(indices(idx_a)), iu_(indices(idx_u)), iqa_(indices(idx_qa)),
      mode_rows_(indices(mode_rows)), tol_(tol), max_iter_(max_iter), near_(near_singular) {
  nv_ = model.nv;
  na_ = static_cast<Index>(ia_.size());
  nu_ = static_cast<Index>(iu_.size());
  nc_ = rows.size();
  if (bp::len(hybrid)) setup_hybrid(hybrid);  // ni_ idle coordinates: the mode block is smaller
  const Index modes = nu_ - ni_;
  if (nc_ < modes || static_cast<Index>(mode_rows_.size()) != modes)
    throw std::invalid_argument(
        "the kernel needs at least as many closure rows as passive velocities");
  Pm_.resize(modes, modes);
  r_.resize(nc_); r_new_.resize(nc_);
  P_.resize(nc_, nv_); P_new_.resize(nc_, nv_);
  Pu_.resize(nc_, nu_); Pa_.resize(nc_, na_); inv_.resize(nu_, nc_); X_.resize(nu_, na_);
  dv_.resize(nv_); dq_.resize(nv_); ddq_.resize(nv_); e_.resize(nc_);
  q_.resize(model.nq); q_pred_.resize(model.nq); q_new_.resize(model.nq);
  q_try_.resize(model.nq);
  wc_.resize(nc_); wu_.resize(nu_); ws_.resize(nu_);
  G_.resize(nu_, nu_); Gi_.resize(nu_, nu_); Mx_.resize(nu_, nv_); Gap_.resize(nc_, nv_);
  x_.resize(nu_); P_keep_.resize(nc_, nv_);
  qa0_.resize(na_); delta_.resize(na_); target_.resize(na_); dqa_.resize(na_);
  du_.resize(nu_); jump_.resize(nv_);
  setup_blocks();
  setup_world();
}

namespace {
PyObject *fallback_type = nullptr;

// SmallLU alone, for the tests (tests/noc/kernel/test_small_lu.py): of a square A (n, n) and
// B (n, m), (whether the factorisation succeeded, det A, A^-1, A^-1 B by the rows' solve,
// A^-1 b and A^-T b of B's first column by the vectors' solves, the upper bound of
// |A^-1|_1); the last five empty (the bound NaN) where it failed.
bp::tuple small_lu(const MatrixXd &A, const MatrixXd &B) {
  if (A.rows() != A.cols() || B.rows() != A.rows() || B.cols() < 1)
    throw std::invalid_argument("small_lu needs a square A and a B with A's rows");
  SmallLU lu;
  const bool ok = lu.compute(A);
  MatrixXd inv, X;
  VectorXd x, xt;
  double bound = std::numeric_limits<double>::quiet_NaN();
  if (ok) {
    lu.inverse(inv);
    X = B;
    lu.solve_in_place(X);
    x = B.col(0);
    lu.solve_in_place(x);
    xt = B.col(0);
    lu.solve_transpose_in_place(xt);
    bound = lu.inverse_norm1_bound();
  }
  return bp::make_tuple(ok, lu.determinant(), inv, X, x, xt, bound);
}

// HandKinematics alone, for the tests (tests/noc/kernel/test_hand_kinematics.py): at q (nq,)
// of a pin.Model, (whether every joint allows the pass, data.oMi[1:] as homogeneous
// matrices stacked (4 (njoints - 1), 4), data.J (6, nv)); Pinocchio's where it does not.
bp::tuple hand_kinematics(bp::object model_obj, const VectorXd &q) {
  const Model &model = bp::extract<const Model &>(model_obj)();
  if (q.size() != model.nq) throw std::invalid_argument("q must have shape (nq,)");
  Data data(model);
  const HandKinematics hand(model);
  hand.run(model, data, q);
  MatrixXd oMi(4 * (model.njoints - 1), 4);
  for (int i = 1; i < model.njoints; ++i)
    oMi.middleRows<4>(4 * (i - 1)) = data.oMi[static_cast<size_t>(i)].toHomogeneousMatrix();
  return bp::make_tuple(hand.ok(), oMi, MatrixXd(data.J));
}

void translate(const KernelFallback &e) { PyErr_SetString(fallback_type, e.what()); }
}  // namespace

}  // namespace noc_kernel

BOOST_PYTHON_MODULE(_kernel) {
  using namespace noc_kernel;
  eigenpy::enableEigenPy();
  bp::object fallback(bp::handle<>(PyErr_NewException("noc._kernel.KernelFallback",
                                                       PyExc_RuntimeError, nullptr)));
  bp::scope().attr("KernelFallback") = fallback;
  fallback_type = fallback.ptr();
  bp::register_exception_translator<KernelFallback>(&translate);
  bp::scope().attr("PINOCCHIO_VERSION") = std::string(PINOCCHIO_VERSION);
  bp::def("small_lu", &small_lu, "SmallLU of a square A and its solve of B, for the tests.");
  bp::class_<ChainKernel, boost::noncopyable> kernel(
      "ChainKernel",
      "The compiled closed-chain dynamics of one chain (see noc.compiled).",
      bp::init<bp::object, const bp::tuple &, const VectorXd &, const VectorXd &,
               const VectorXd &, const VectorXd &, double, int, double,
               bp::optional<const bp::tuple &>>());
  // --- completion and inverse dynamics ---
  kernel.def("inverse_closed", &ChainKernel::inverse_closed)
      .def("inverse_closed_batch", &ChainKernel::inverse_closed_batch)
      .def("inverse_motion", &ChainKernel::inverse_motion)
      .def("inverse_from", &ChainKernel::inverse_from)
      .def("inverse_closed_checked", &ChainKernel::inverse_closed_checked)
      .def("closes", &ChainKernel::closes)
      .def("normalized_rows", &ChainKernel::normalized_rows)
      .add_property("blocks", +[](const ChainKernel &k) { return k.blocks_.size(); },
                    "the number of independent blocks of Phi_u (blocks.cpp)")
      .def("last_q", &ChainKernel::last_q);

  // --- the closure rows alone, for the tests (rows_kinds.cpp) ---
  kernel.def("closure_rows", &closure_rows)
      .def("closure_accelerations", &closure_accelerations);

  // --- forward dynamics and the joint-space model (forward.cpp) ---
  kernel.def("dynamics_closed", &ChainKernel::dynamics_closed)
      .def("dynamics_closed_batch", &ChainKernel::dynamics_closed_batch)
      .def("dynamics_from", &ChainKernel::dynamics_from)
      .def("dynamics_motion", &ChainKernel::dynamics_motion)
      .def("dynamics_width", &ChainKernel::dynamics_width);

  // --- idle coordinates and redundant actuation (hybrid.cpp) ---
  kernel.def("hybrid_motion", &ChainKernel::hybrid_motion)
      .def("hybrid_from", &ChainKernel::hybrid_from)
      .def("set_redundant", &ChainKernel::set_redundant)
      .def("redundant_motion", &ChainKernel::redundant_motion);

  // --- method noc, the regressor and the threads (noc_method.cpp, regressor.cpp) ---
  kernel.def_readwrite("literal", &ChainKernel::literal_,
                       "method noc: the tree forces body by body (eq. 30), not by rnea")
      .def("regressor_closed_batch", &ChainKernel::regressor_closed_batch)
      .def("regressor_motion", &ChainKernel::regressor_motion)
      .def_readwrite("threads", &ChainKernel::threads_,
                     "the threads of a batch of independent samples (NOC_KERNEL_THREADS)")
      .def_readonly("last_threads", &ChainKernel::last_threads_,
                    "the threads the last batch of independent samples used");

  // --- one kinematic pass (passes.cpp) ---
  kernel.add_property(
      "world", +[](const ChainKernel &k) { return k.world_; },
      +[](ChainKernel &k, bool on) { k.world_ = on && k.world_ok_; },
      "whether the inverse dynamics reuses the closure pass (passes.cpp); settable to False "
      "(forwardKinematics and rnea, for the tests), True only where every joint allows it");

  // --- the closure pass's kinematics by hand (kinematics.cpp) ---
  kernel.add_property(
      "hand", +[](const ChainKernel &k) { return k.hand_on_; },
      +[](ChainKernel &k, bool on) {
        k.hand_on_ = on && k.hand_.ok();
        k.q_data_.resize(0);  // data.J and data.oMi of the other pass: not reused
      },
      "whether the closure pass writes data.oMi and data.J by hand (kinematics.cpp); "
      "settable to False (computeJointJacobians, for the tests), True only where every "
      "joint allows it");
  bp::def("hand_kinematics", &hand_kinematics,
          "(oMi (4 njoints, 4), J (6, nv), by hand) at q of a pin.Model, for the tests");

  // --- the lean one-sample entries (lean.cpp) ---
  kernel.def("inverse_lean", &ChainKernel::inverse_lean)
      .def("dynamics_lean", &ChainKernel::dynamics_lean)
      .def("set_native", &ChainKernel::set_native)
      .add_property("native", &ChainKernel::has_native)
      .def("native_rows", &ChainKernel::native_rows)
      .def("inverse_native", &ChainKernel::inverse_native)
      .def("dynamics_native", &ChainKernel::dynamics_native)
      .def("inverse_guess", &ChainKernel::inverse_guess)
      .def("dynamics_guess", &ChainKernel::dynamics_guess);
}
