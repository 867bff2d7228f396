// The lean one-sample entries (noc.compiled.lean): inverse dynamics, forward dynamics and the
// joint-space model at a closed form's q, or tracked from a guess (q_guess).
//
// The Python layer checks only what it must before the call (the types and shapes of qa and
// the other vectors, and qa's finiteness, which the closed form reads); what it skips to save
// its per-call cost is checked here, at the boundary: the sizes of every vector (a wrong size
// would read out of bounds in Pinocchio, whose asserts are compiled out), the finiteness of
// q and the vectors, and, on a manifold (a quaternion in q), that q is normalised to 1e-10
// (ClosedChain._closed_form's test) before it is normalised. Anything the Python path would
// refuse or warn about is handed back (KernelFallback), so that it reports it with its own
// error.
#include "kernel.hpp"

#include <pinocchio/algorithm/joint-configuration.hpp>

namespace noc_kernel {

namespace {
// The vectors of one lean sample, each (na,) and finite (w not read if ``only_v``: the
// joint-space model takes no tau); handed back otherwise.
void check_vectors(Index na, const VectorXd &v, const VectorXd &w, bool only_v) {
  if (v.size() != na || (!only_v && w.size() != na))
    throw KernelFallback("an input of the wrong size");
  if (!v.allFinite() || (!only_v && !w.allFinite()))
    throw KernelFallback("an input that is not finite");
}
}  // namespace

// q (nq,) checked and normalised on the manifold; KernelFallback where the Python path would
// report it.
VectorXd ChainKernel::lean_q(const VectorXd &q) const {
  if (q.size() != model.nq) throw KernelFallback("a configuration of the wrong size");
  if (!q.allFinite()) throw KernelFallback("a configuration that is not finite");
  if (model.nq == model.nv) return q;
  if (!pinocchio::isNormalized(model, q, 1e-10))
    throw KernelFallback("a configuration off the manifold");
  VectorXd out = q;
  pinocchio::normalize(model, out);
  return out;
}

VectorXd ChainKernel::inverse_lean(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                                   double accepted) {
  check_vectors(na_, dqa, ddqa, false);
  return inverse_closed_checked(lean_q(q), dqa, ddqa, accepted);
}

VectorXd ChainKernel::dynamics_lean(int op, const VectorXd &q, const VectorXd &dqa,
                                    const VectorXd &tau, double accepted) {
  dynamics_width(op);  // a known operation
  check_vectors(na_, dqa, tau, op == kJointSpace);
  return dynamics_closed(op, lean_q(q), dqa, tau, accepted);
}

// The start of a completion from a guess (nq,), as noc.compiled.chains.start_q takes one:
// normalised on the manifold (ClosedChain._normalized: a block that cannot be is handed back,
// for the Python path to report), and used only if it closes to the chain's tol (else handed
// back: the Python path projects it onto the closures, tracking.start_of). q_ then holds it,
// with its pass: r_, P_, the tangent X_ and the signature sig_, which follow(.., known) reuses
// (follow(.., !known) would compute them again).
void ChainKernel::guess_start(const VectorXd &guess) {
  if (guess.size() != model.nq) throw KernelFallback("a guess of the wrong size");
  if (!guess.allFinite()) throw KernelFallback("a guess that is not finite");
  q_ = guess;
  if (model.nq != model.nv) {
    pinocchio::normalize(model, q_);
    if (!pinocchio::isNormalized(model, q_, 1e-10))
      throw KernelFallback("a guess with a block that cannot be normalised");
  }
  evaluate(q_, r_, P_);
  if (!(r_.norm() <= tol_)) throw KernelFallback("the guess does not close");
  have_x_ = tangent(P_);
  sig_ = signature(P_);
}

VectorXd ChainKernel::inverse_guess(const VectorXd &guess, const VectorXd &qa,
                                    const VectorXd &dqa, const VectorXd &ddqa) {
  if (qa.size() != na_ || dqa.size() != na_ || ddqa.size() != na_)
    throw KernelFallback("an input of the wrong size");
  guess_start(guess);
  follow(qa, true, true);
  VectorXd tau(na_);
  inverse_at(dqa, ddqa, tau);
  return tau;
}

VectorXd ChainKernel::dynamics_guess(int op, const VectorXd &guess, const VectorXd &qa,
                                     const VectorXd &dqa, const VectorXd &tau) {
  const Index width = dynamics_width(op);  // a known operation
  if (qa.size() != na_ || dqa.size() != na_ || (op != kJointSpace && tau.size() != na_))
    throw KernelFallback("an input of the wrong size");
  guess_start(guess);
  follow(qa, true, true);
  VectorXd out(width);
  dynamics_at(op, dqa, tau, out);
  return out;
}

void ChainKernel::set_native(std::uintptr_t address, const VectorXd &context,
                             bp::object owner) {
  if (address == 0) throw std::invalid_argument("a native completion needs a function address");
  native_ = reinterpret_cast<NativeCompletion>(address);
  native_ctx_ = context;
  native_owner_ = owner;
}

// q (nq,) of qa by the native closed form: qa's size and finiteness checked first (the
// closed form reads it), q then checked and normalised as a Python closed form's (lean_q).
void ChainKernel::native_q(const CRef &qa, VectorXd &q) const {
  if (!native_) throw KernelFallback("no native completion");
  if (qa.size() != na_) throw KernelFallback("an input of the wrong size");
  if (!qa.allFinite()) throw KernelFallback("an input that is not finite");
  q.resize(model.nq);
  if (native_(qa.data(), q.data(), native_ctx_.data()) != 0)
    throw KernelFallback("the native completion declines this sample");
  q = lean_q(q);
}

MatrixXd ChainKernel::native_rows(const MatrixXd &QA) const {
  if (QA.cols() != na_) throw KernelFallback("actuated coordinates of the wrong width");
  MatrixXd out(QA.rows(), model.nq);
  VectorXd qa(na_), q(model.nq);
  for (Index s = 0; s < QA.rows(); ++s) {
    qa = QA.row(s).transpose();
    native_q(qa, q);
    out.row(s) = q.transpose();
  }
  return out;
}

VectorXd ChainKernel::inverse_native(const VectorXd &qa, const VectorXd &dqa,
                                     const VectorXd &ddqa, double accepted) {
  check_vectors(na_, dqa, ddqa, false);
  VectorXd q;
  native_q(qa, q);
  return inverse_closed_checked(q, dqa, ddqa, accepted);
}

VectorXd ChainKernel::dynamics_native(int op, const VectorXd &qa, const VectorXd &dqa,
                                      const VectorXd &tau, double accepted) {
  dynamics_width(op);  // a known operation
  check_vectors(na_, dqa, tau, op == kJointSpace);
  VectorXd q;
  native_q(qa, q);
  return dynamics_closed(op, q, dqa, tau, accepted);
}

}  // namespace noc_kernel
