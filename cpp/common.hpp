// noc._kernel: what every part of the kernel shares: the includes, the names, the
// fallback exception, the tracking's constants and small helpers (see kernel.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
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
// A vector argument without a copy: a VectorXd, or a column of a MatrixXd (a batch's inputs,
// transposed once so that each sample's column is contiguous).
using CRef = Eigen::Ref<const VectorXd>;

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

// The 1-norm of A (its largest column sum of |a_ij|; 0 for an empty A), NaN if an entry is.
inline double norm1(const MatrixXd &A) {
  double out = 0.0;
  for (Index j = 0; j < A.cols(); ++j) {
    double s = 0.0;
    for (Index i = 0; i < A.rows(); ++i) s += std::abs(A(i, j));
    if (!(s <= out)) out = s;  // keeps a NaN
  }
  return out;
}

// Small dense products by plain loops (issue 26, speed): at the sizes of the closure rows
// (nc, nu, na, nv of a few), Eigen's lazy product of dynamic sizes spends several times the
// flops in its indexing. Column-major, contiguous operands (MatrixXd, VectorXd, a Ref to a
// column); out must have the product's shape already (the work arrays are sized once).
// out = op(A) B (op '=') or out -= op(A) B (op '-'), op(A) = A^T for A (k, m) where
// transposed, A for A (m, k) otherwise; B (k, n): out (m, n).
template <bool transposed, char op, class DA, class DB, class DO>
inline void small_product(const DA &A, const DB &B, DO &out) {
  const Index m = transposed ? A.cols() : A.rows(), k = transposed ? A.rows() : A.cols();
  const Index n = B.cols();
  const double *a = A.data(), *b = B.data();
  double *o = out.data();
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) {
      double s = 0.0;
      for (Index l = 0; l < k; ++l) s += a[transposed ? i * k + l : l * m + i] * b[j * k + l];
      if (op == '=')
        o[j * m + i] = s;
      else
        o[j * m + i] -= s;
    }
}
template <char op = '=', class DA, class DB, class DO>
inline void small_atb(const DA &A, const DB &B, DO &out) {  // out (=, -=) A^T B
  small_product<true, op>(A, B, out);
}
template <char op = '=', class DA, class DB, class DO>
inline void small_ab(const DA &A, const DB &B, DO &out) {  // out (=, -=) A B
  small_product<false, op>(A, B, out);
}

inline std::vector<Index> indices(const VectorXd &v) {
  std::vector<Index> out(static_cast<size_t>(v.size()));
  for (Index i = 0; i < v.size(); ++i) out[static_cast<size_t>(i)] = static_cast<Index>(v[i]);
  return out;
}

inline SE3 placement(const MatrixXd &M, Index row) {
  return SE3(M.block<3, 3>(row, 0), M.block<3, 1>(row, 3));
}

}  // namespace noc_kernel
