// The lean one-sample entries (noc.compiled.lean): inverse dynamics, forward dynamics and the
// joint-space model at a closed form's q.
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
  if (dqa.size() != na_ || ddqa.size() != na_)
    throw KernelFallback("an input of the wrong size");
  if (!dqa.allFinite() || !ddqa.allFinite())
    throw KernelFallback("an input that is not finite");
  return inverse_closed_checked(lean_q(q), dqa, ddqa, accepted);
}

VectorXd ChainKernel::dynamics_lean(int op, const VectorXd &q, const VectorXd &dqa,
                                    const VectorXd &tau, double accepted) {
  dynamics_width(op);  // a known operation
  if (dqa.size() != na_ || (op != kJointSpace && tau.size() != na_))
    throw KernelFallback("an input of the wrong size");
  if (!dqa.allFinite() || (op != kJointSpace && !tau.allFinite()))
    throw KernelFallback("an input that is not finite");
  return dynamics_closed(op, lean_q(q), dqa, tau, accepted);
}

}  // namespace noc_kernel
