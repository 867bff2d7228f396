// The Boost.Python module noc._kernel and the ChainKernel constructor.
#include "kernel.hpp"

namespace noc_kernel {

ChainKernel::ChainKernel(bp::object model_, const bp::tuple &rows_, const VectorXd &idx_a,
                         const VectorXd &idx_u, const VectorXd &idx_qa,
                         const VectorXd &mode_rows, double tol, int max_iter,
                         double near_singular)
    : model_obj(model_), model(bp::extract<const Model &>(model_obj)()), data(model),
      rows(model, rows_), ia_(indices(idx_a)), iu_(indices(idx_u)), iqa_(indices(idx_qa)),
      mode_rows_(indices(mode_rows)), tol_(tol), max_iter_(max_iter), near_(near_singular) {
  nv_ = model.nv;
  na_ = static_cast<Index>(ia_.size());
  nu_ = static_cast<Index>(iu_.size());
  nc_ = rows.size();
  if (nc_ < nu_ || static_cast<Index>(mode_rows_.size()) != nu_)
    throw std::invalid_argument(
        "the kernel needs at least as many closure rows as passive velocities");
  Pm_.resize(nu_, nu_);
  r_.resize(nc_); r_new_.resize(nc_);
  P_.resize(nc_, nv_); P_new_.resize(nc_, nv_);
  Pu_.resize(nc_, nu_); Pa_.resize(nc_, na_); inv_.resize(nu_, nc_); X_.resize(nu_, na_);
  dv_.resize(nv_); dq_.resize(nv_); ddq_.resize(nv_); e_.resize(nc_);
  q_.resize(model.nq); q_pred_.resize(model.nq); q_new_.resize(model.nq);
  q_try_.resize(model.nq);
}

namespace {
PyObject *fallback_type = nullptr;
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
  bp::class_<ChainKernel, boost::noncopyable> kernel(
      "ChainKernel",
      "The compiled closed-chain dynamics of one chain (see noc.dynamics.compiled).",
      bp::init<bp::object, const bp::tuple &, const VectorXd &, const VectorXd &,
               const VectorXd &, const VectorXd &, double, int, double>());
  // --- completion and inverse dynamics ---
  kernel.def("inverse_closed", &ChainKernel::inverse_closed)
      .def("inverse_closed_batch", &ChainKernel::inverse_closed_batch)
      .def("inverse_motion", &ChainKernel::inverse_motion)
      .def("inverse_from", &ChainKernel::inverse_from)
      .def("inverse_closed_checked", &ChainKernel::inverse_closed_checked)
      .def("closes", &ChainKernel::closes)
      .def("last_q", &ChainKernel::last_q);

  // --- forward dynamics and the joint-space model (forward.cpp) ---

  // --- idle coordinates and redundant actuation (hybrid.cpp) ---

  // --- method noc, the regressor and the threads (noc_method.cpp, regressor.cpp) ---

  // --- the lean one-sample entries (lean.cpp) ---
  kernel.def("inverse_lean", &ChainKernel::inverse_lean);
}
