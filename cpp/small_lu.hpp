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
#pragma once

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace noc_kernel {

class SmallLU {
 public:
  // Factors the square A (n, n); false where a pivot is zero or not a number (singular).
  bool compute(const Eigen::Ref<const Eigen::MatrixXd> &A) {
    const Eigen::Index n = A.rows();
    if (lu_.rows() != n || lu_.cols() != n) lu_.resize(n, n);
    lu_ = A;
    perm_.resize(static_cast<size_t>(n));
    sign_ = 1;
    ok_ = false;
    double *__restrict a = lu_.data();  // column-major: a[i + j n] is (i, j)
    for (Eigen::Index k = 0; k < n; ++k) {
      double *__restrict ck = a + k * n;
      Eigen::Index p = k;
      double best = std::abs(ck[k]);
      for (Eigen::Index i = k + 1; i < n; ++i) {
        const double v = std::abs(ck[i]);
        if (v > best) {
          best = v;
          p = i;
        }
      }
      perm_[static_cast<size_t>(k)] = p;
      if (!(best > 0.0)) return false;
      if (p != k) {
        for (Eigen::Index j = 0; j < n; ++j) std::swap(a[k + j * n], a[p + j * n]);
        sign_ = -sign_;
      }
      const double inv = 1.0 / ck[k];
      for (Eigen::Index i = k + 1; i < n; ++i) ck[i] *= inv;
      for (Eigen::Index j = k + 1; j < n; ++j) {
        double *__restrict cj = a + j * n;
        const double f = cj[k];
        for (Eigen::Index i = k + 1; i < n; ++i) cj[i] -= ck[i] * f;
      }
    }
    ok_ = true;
    return true;
  }

  // det A after compute(); 0 where compute() returned false.
  double determinant() const {
    if (!ok_) return 0.0;
    double d = sign_;
    for (Eigen::Index k = 0; k < lu_.rows(); ++k) d *= lu_(k, k);
    return d;
  }

  // B (n, m), a MatrixXd or a VectorXd, replaced by A^-1 B, after a compute() that returned
  // true. With several columns, the substitutions run on a row-major copy of B, a row at a
  // time over all the columns (the inner loops then carry no dependency, and vectorise).
  template <class Dense>
  void solve_in_place(Dense &B) const {
    const Eigen::Index n = lu_.rows();
    if (B.rows() != n) throw std::invalid_argument("SmallLU: a right-hand side of another size");
    if (B.cols() == 1) {
      solve_vector(B.data());
      return;
    }
    W_ = B;
    solve_rows();
    B = W_;
  }

  // out (n, n) = A^-1, after a compute() that returned true.
  void inverse(Eigen::MatrixXd &out) const {
    W_.setIdentity(lu_.rows(), lu_.rows());
    solve_rows();
    out = W_;
  }

 private:
  // b (n,) replaced by A^-1 b: P b, then L y = P b (L unit lower), then U x = y.
  void solve_vector(double *__restrict b) const {
    const Eigen::Index n = lu_.rows();
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index p = perm_[static_cast<size_t>(k)];
      if (p != k) std::swap(b[k], b[p]);
    }
    const double *__restrict a = lu_.data();
    for (Eigen::Index k = 0; k < n; ++k) {
      const double x = b[k];
      const double *__restrict ck = a + k * n;
      for (Eigen::Index i = k + 1; i < n; ++i) b[i] -= ck[i] * x;
    }
    for (Eigen::Index k = n - 1; k >= 0; --k) {
      const double *__restrict ck = a + k * n;
      b[k] /= ck[k];
      const double x = b[k];
      for (Eigen::Index i = 0; i < k; ++i) b[i] -= ck[i] * x;
    }
  }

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
  int sign_ = 1;
  bool ok_ = false;
};

}  // namespace noc_kernel
