// SmallLU: the LU factorisation with partial pivoting of the kernel's small square matrices
// (Phi_u, its normal matrix, the mode block), in plain loops on storage kept between calls.
//
// Eigen's dynamic-size PartialPivLU and FullPivLU run blocked algorithms (triangular solves
// with matrix-product kernels) and allocate their work per call; on the 2x2 to 12x12
// matrices of a sample this overhead is most of their cost. This is LAPACK's unblocked
// dgetf2: at step k the row with the largest |a_ik| (i >= k, the first of equals) is swapped
// into row k, the column below the pivot is divided by it and the trailing block updated.
// A zero (or NaN) pivot stops the factorisation: compute() returns false, as dgetrf reports
// info > 0, and the callers treat the matrix as singular.
//
// The loops are written once, as templates on the size: for n up to kFixed the compiler
// sees the trip counts (and unrolls them); larger n take the same loops with the size at
// run time. The arithmetic, and so the result, is the same either way.
#pragma once

#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace noc_kernel {

namespace small_lu_detail {

using Eigen::Index;
constexpr int kFixed = 12;  // the largest size with its own compiled loops

// f(std::integral_constant<int, N>) with N = n for 1 <= n <= kFixed, else N = -1 (n at run
// time); the callee reads the size as size<N>(n).
template <int N = 1, class F>
decltype(auto) dispatch(Index n, F &&f) {
  if constexpr (N > kFixed) {
    return f(std::integral_constant<int, -1>{});
  } else {
    if (n == N) return f(std::integral_constant<int, N>{});
    return dispatch<N + 1>(n, std::forward<F>(f));
  }
}

template <int N>
constexpr Index size(Index n) {
  return N > 0 ? N : n;
}

// a (n, n) column-major, replaced by L (unit lower, below the diagonal) and U; perm[k] the
// row swapped with row k at step k; sign the swaps' sign. false at a zero or NaN pivot.
template <int N>
bool factor(double *__restrict a, Index n_, Index *__restrict perm, int &sign) {
  const Index n = size<N>(n_);
  sign = 1;
  for (Index k = 0; k < n; ++k) {
    double *__restrict ck = a + k * n;
    Index p = k;
    double best = std::abs(ck[k]);
    for (Index i = k + 1; i < n; ++i) {
      const double v = std::abs(ck[i]);
      if (v > best) {
        best = v;
        p = i;
      }
    }
    perm[k] = p;
    if (!(best > 0.0)) return false;
    if (p != k) {
      for (Index j = 0; j < n; ++j) std::swap(a[k + j * n], a[p + j * n]);
      sign = -sign;
    }
    const double inv = 1.0 / ck[k];
    for (Index i = k + 1; i < n; ++i) ck[i] *= inv;
    for (Index j = k + 1; j < n; ++j) {
      double *__restrict cj = a + j * n;
      const double f = cj[k];
      for (Index i = k + 1; i < n; ++i) cj[i] -= ck[i] * f;
    }
  }
  return true;
}

// b (n,) replaced by A^-1 b: P b, then L y = P b (L unit lower), then U x = y.
template <int N>
void solve(const double *__restrict a, const Index *__restrict perm, Index n_,
           double *__restrict b) {
  const Index n = size<N>(n_);
  for (Index k = 0; k < n; ++k) {
    const Index p = perm[k];
    if (p != k) std::swap(b[k], b[p]);
  }
  for (Index k = 0; k < n; ++k) {
    const double x = b[k];
    const double *__restrict ck = a + k * n;
    for (Index i = k + 1; i < n; ++i) b[i] -= ck[i] * x;
  }
  for (Index k = n - 1; k >= 0; --k) {
    const double *__restrict ck = a + k * n;
    b[k] /= ck[k];
    const double x = b[k];
    for (Index i = 0; i < k; ++i) b[i] -= ck[i] * x;
  }
}

// b (n,) replaced by A^-T b: U^T y = b, then L^T z = y, then the row swaps undone in
// reverse order (A^T = U^T L^T P).
template <int N>
void solve_transpose(const double *__restrict a, const Index *__restrict perm, Index n_,
                     double *__restrict x) {
  const Index n = size<N>(n_);
  for (Index k = 0; k < n; ++k) {  // U^T y = b: row k of U^T is column k of U
    const double *__restrict ck = a + k * n;
    double s = x[k];
    for (Index i = 0; i < k; ++i) s -= ck[i] * x[i];
    x[k] = s / ck[k];
  }
  for (Index k = n - 1; k >= 0; --k) {  // L^T z = y, L unit lower
    const double *__restrict ck = a + k * n;
    double s = x[k];
    for (Index i = k + 1; i < n; ++i) s -= ck[i] * x[i];
    x[k] = s;
  }
  for (Index k = n - 1; k >= 0; --k) {
    const Index p = perm[k];
    if (p != k) std::swap(x[k], x[p]);
  }
}

// The bound of |A^-1|_1 of SmallLU::inverse_norm1_bound; w (n,) work.
template <int N>
double bound(const double *__restrict a, Index n_, double *__restrict w) {
  const Index n = size<N>(n_);
  for (Index k = 0; k < n; ++k) {  // M(U)^T y = e
    const double *__restrict ck = a + k * n;
    double s = 1.0;
    for (Index i = 0; i < k; ++i) s += std::abs(ck[i]) * w[i];
    w[k] = s / std::abs(ck[k]);
  }
  double out = 0.0;
  for (Index k = n - 1; k >= 0; --k) {  // M(L)^T w = y
    const double *__restrict ck = a + k * n;
    double s = w[k];
    for (Index i = k + 1; i < n; ++i) s += std::abs(ck[i]) * w[i];
    w[k] = s;
    if (!(s <= out)) out = s;  // keeps a NaN
  }
  return out;
}

}  // namespace small_lu_detail

class SmallLU {
 public:
  // Factors the square A (n, n); false where a pivot is zero or not a number (singular).
  bool compute(const Eigen::Ref<const Eigen::MatrixXd> &A) {
    namespace d = small_lu_detail;
    const Eigen::Index n = A.rows();
    if (lu_.rows() != n || lu_.cols() != n) lu_.resize(n, n);
    lu_ = A;
    perm_.resize(static_cast<size_t>(n));
    ok_ = d::dispatch(n, [&](auto N) {
      return d::factor<decltype(N)::value>(lu_.data(), n, perm_.data(), sign_);
    });
    return ok_;
  }

  // det A after compute(); 0 where compute() returned false.
  double determinant() const {
    if (!ok_) return 0.0;
    double d = sign_;
    for (Eigen::Index k = 0; k < lu_.rows(); ++k) d *= lu_(k, k);
    return d;
  }

  // B (n, m), a MatrixXd or a VectorXd, replaced by A^-1 B, after a compute() that returned
  // true. Up to kFixed unknowns, column by column with the loops of that size (B's columns
  // are contiguous); above, on a row-major copy of B, a row at a time over all the columns
  // (the inner loops then carry no dependency, and vectorise).
  template <class Dense>
  void solve_in_place(Dense &B) const {
    static_assert(!Dense::IsRowMajor, "SmallLU solves column-major MatrixXd or VectorXd");
    namespace d = small_lu_detail;
    const Eigen::Index n = lu_.rows(), m = B.cols();
    if (B.rows() != n) throw std::invalid_argument("SmallLU: a right-hand side of another size");
    if (m == 1 || n <= d::kFixed) {
      double *b = B.data();
      d::dispatch(n, [&](auto N) {
        for (Eigen::Index j = 0; j < m; ++j)
          d::solve<decltype(N)::value>(lu_.data(), perm_.data(), n, b + j * n);
      });
      return;
    }
    W_ = B;
    solve_rows();
    B = W_;
  }

  // b (n,) replaced by A^-T b, after a compute() that returned true.
  void solve_transpose_in_place(Eigen::Ref<Eigen::VectorXd> b) const {
    namespace d = small_lu_detail;
    const Eigen::Index n = lu_.rows();
    if (b.size() != n) throw std::invalid_argument("SmallLU: a right-hand side of another size");
    double *x = b.data();
    d::dispatch(n, [&](auto N) {
      d::solve_transpose<decltype(N)::value>(lu_.data(), perm_.data(), n, x);
    });
  }

  // An upper bound of |A^-1|_1 in O(n^2), after a compute() that returned true: with
  // P A = L U, |A^-1| = |U^-1 L^-1| <= |U^-1| |L^-1| <= M(U)^-1 M(L)^-1 entry by entry, where
  // M(T), T's comparison matrix (|t_kk| on the diagonal, -|t_ik| elsewhere), is an M-matrix
  // with a non-negative inverse; the bound is that product's largest column sum, the largest
  // entry of w = M(L)^-T M(U)^-T e (e all ones). NaN if an entry of the factors is.
  double inverse_norm1_bound() const {
    namespace d = small_lu_detail;
    const Eigen::Index n = lu_.rows();
    bound_.resize(n);
    double *w = bound_.data();
    return d::dispatch(n, [&](auto N) { return d::bound<decltype(N)::value>(lu_.data(), n, w); });
  }

  // out (n, n) = A^-1, after a compute() that returned true.
  void inverse(Eigen::MatrixXd &out) const {
    W_.setIdentity(lu_.rows(), lu_.rows());
    solve_rows();
    out = W_;
  }

 private:
  // W_ (n, m) replaced by A^-1 W_, by rows.
  void solve_rows() const {
    const Eigen::Index n = lu_.rows(), m = W_.cols();
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index p = perm_[static_cast<size_t>(k)];
      if (p != k) W_.row(k).swap(W_.row(p));
    }
    const double *__restrict a = lu_.data();
    double *__restrict w = W_.data();  // row-major: w[i m + j] is (i, j)
    for (Eigen::Index k = 0; k < n; ++k) {
      const double *__restrict wk = w + k * m;
      for (Eigen::Index i = k + 1; i < n; ++i) {
        const double l = a[i + k * n];
        double *__restrict wi = w + i * m;
        for (Eigen::Index j = 0; j < m; ++j) wi[j] -= l * wk[j];
      }
    }
    for (Eigen::Index k = n - 1; k >= 0; --k) {
      double *__restrict wk = w + k * m;
      const double u = a[k + k * n];
      for (Eigen::Index j = 0; j < m; ++j) wk[j] /= u;
      for (Eigen::Index i = 0; i < k; ++i) {
        const double c = a[i + k * n];
        double *__restrict wi = w + i * m;
        for (Eigen::Index j = 0; j < m; ++j) wi[j] -= c * wk[j];
      }
    }
  }

  Eigen::MatrixXd lu_;
  std::vector<Eigen::Index> perm_;  // at step k, row k was swapped with row perm_[k]
  mutable Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> W_;  // work
  mutable Eigen::VectorXd bound_;                                                   // work
  int sign_ = 1;
  bool ok_ = false;
};

}  // namespace noc_kernel
