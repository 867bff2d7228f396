// The lean one-sample entry of inverse dynamics (noc.compiled.inverse.inverse_lean).
//
// The Python layer checks only what it must before the call (the types and shapes of qa, dqa,
// ddqa and qa's finiteness, which the closed form reads); what it skips to save its
// per-call cost is checked here, at the boundary: the sizes of every vector (a wrong size
// would read out of bounds in Pinocchio, whose asserts are compiled out) and the finiteness
// of q, dqa and ddqa. Anything the Python path would refuse or warn about is handed back
// (KernelFallback), so that it reports it with its own error.
#include "kernel.hpp"

namespace noc_kernel {

VectorXd ChainKernel::inverse_lean(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                                   double accepted) {
  if (q.size() != model.nq || dqa.size() != na_ || ddqa.size() != na_)
    throw KernelFallback("an input of the wrong size");
  if (!q.allFinite() || !dqa.allFinite() || !ddqa.allFinite())
    throw KernelFallback("an input that is not finite");
  return inverse_closed_checked(q, dqa, ddqa, accepted);
}

}  // namespace noc_kernel
