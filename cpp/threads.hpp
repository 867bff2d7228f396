// Batches of independent samples on several threads (issue 26 item 5), for ChainKernel.
//
// ChainKernel is not thread-safe (its Data, closure datas and work arrays are per kernel), so
// each thread works on its own copy of the kernel, made and destroyed with the GIL held (a
// copy holds a reference to the pin.Model object). The kernel itself is not used while the
// GIL is released: another Python thread may call it meanwhile. The samples are split in
// contiguous blocks, one per thread, and each sample is computed from its own inputs only,
// so that the numbers are identical to one thread's.
#pragma once

#include <algorithm>
#include <exception>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include "kernel.hpp"

namespace noc_kernel {

// The fewest samples per thread: below, starting a thread costs more than it saves.
constexpr Index kMinBlock = 32;
// The most threads a batch starts, whatever it is asked (noc.compiled.threads checks too).
constexpr Index kMaxThreads = 256;

// The boundary check of a batch's arrays: Q (N, nq) or QA (N, na) as ``rows``, DQA and DDQA
// (N, na). A mismatch would read past the arrays (the Python layer validates its calls; this
// guards a direct call of the kernel): std::invalid_argument, a ValueError in Python.
inline void check_batch(const ChainKernel &kernel, const MatrixXd &rows, Index row_size,
                        const MatrixXd &DQA, const MatrixXd &DDQA) {
  if (rows.cols() != row_size || DQA.rows() != rows.rows() || DDQA.rows() != rows.rows() ||
      DQA.cols() != kernel.na_ || DDQA.cols() != kernel.na_)
    throw std::invalid_argument("the batch's arrays do not match: (N, nq) or (N, na) "
                                "positions, (N, na) rates and accelerations");
}

// The GIL released for the scope: no Python object may be touched inside.
class WithoutGil {
 public:
  WithoutGil() : state_(PyEval_SaveThread()) {}
  ~WithoutGil() { PyEval_RestoreThread(state_); }
  WithoutGil(const WithoutGil &) = delete;
  WithoutGil &operator=(const WithoutGil &) = delete;

 private:
  PyThreadState *state_;
};

// sample(k, s) for s in [0, n), k the kernel to compute it with: on one thread (k = kernel)
// or on up to kernel.threads_ threads when each gets kMinBlock samples or more. The first
// exception in sample order is rethrown with the GIL held (KernelFallback hands back).
template <class Sample>
void parallel(ChainKernel &kernel, Index n, const Sample &sample) {
  const Index asked = std::min<Index>(std::max(kernel.threads_, 1), kMaxThreads);
  const Index t = std::max<Index>(1, std::min<Index>(asked, n / kMinBlock));
  kernel.last_threads_ = static_cast<int>(t);
  if (t == 1) {
    for (Index s = 0; s < n; ++s) sample(kernel, s);
    return;
  }
  std::vector<std::unique_ptr<ChainKernel>> copies;
  for (Index w = 0; w < t; ++w) copies.push_back(std::make_unique<ChainKernel>(kernel));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(t));
  {
    WithoutGil released;
    auto block = [&](Index w) {
      const size_t i = static_cast<size_t>(w);
      try {
        for (Index s = n * w / t; s < n * (w + 1) / t; ++s) sample(*copies[i], s);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    Index started = 1;
    try {
      for (; started < t; ++started) pool.emplace_back(block, started);
    } catch (const std::system_error &) {
      // no more threads to be had: this thread computes the blocks not started
    }
    block(0);
    for (Index w = started; w < t; ++w) block(w);
    for (std::thread &th : pool) th.join();
  }
  for (const std::exception_ptr &e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace noc_kernel
