// Idle coordinates for ChainKernel (noc.sample.hybrid, noc.model.idle): a chain whose passive
// block Phi_u has rank nu - ni, the ni idle spins of rods about their own lines.
//
// The completion's steps are minimum-norm (the pseudo-inverse truncated at rank nu - ni, as
// noc.model.newton and tracking.tangent take them): a spin is not determined by the closures,
// so the configuration reached depends on the steps, and only the same steps give Python's q.
// The idle basis N is the null space of Phi_u from its SVD, turned (Procrustes) to the
// previous sample's N or the reference's; dq = L dqa + N dq_idle; the hybrid acceleration
// ddq = ddq0 + N y with (N^T M N) y = -N^T w (no force along N); tau_a = L^T (w + M N y).
// Whatever Python would refuse or warn about here, or decides on a threshold that rounding
// could tip, is handed back (KernelFallback).
#include "kernel.hpp"

#include <algorithm>
#include <limits>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace noc_kernel {

namespace {
constexpr double kIdleRank = 1e-8;    // MinimumNormFactor: singular value nu - ni + 1 is zero
constexpr double kEigenCut = 1e-12;   // hybrid._solve_sym: eigenvalues kept above this
constexpr double kMargin = 0.9;       // hand back within 10 % of Python's thresholds
constexpr double kCutBand = 1e2;      // ... and eigenvalues within 100x of the cut
constexpr double kAlignMin = 1e-3;    // N^T N_prev nearly singular: the turn is ill defined
}  // namespace

// hybrid = (ni, Q_ref (nu, nu - ni), N_ref (nv, ni)), as noc.compiled.hybrid.hybrid_spec
// builds it; mode_rows_ then holds the nu - ni rows of the reduced block (tracking._reduced).
void ChainKernel::setup_hybrid(const bp::tuple &hybrid) {
  if (bp::len(hybrid) != 3) throw std::invalid_argument("hybrid: (ni, Q_ref, N_ref)");
  ni_ = bp::extract<Index>(hybrid[0]);
  Qref_ = bp::extract<MatrixXd>(hybrid[1]);
  Nref_ = bp::extract<MatrixXd>(hybrid[2]);
  rank_ = nu_ - ni_;
  if (ni_ < 1 || rank_ < 1 || Qref_.rows() != nu_ || Qref_.cols() != rank_ ||
      Nref_.rows() != nv_ || Nref_.cols() != ni_)
    throw std::invalid_argument("hybrid: Q_ref (nu, nu - ni) and N_ref (nv, ni) expected");
  for (Index row : mode_rows_)
    if (row < 0 || row >= nc_) throw std::invalid_argument("hybrid: a mode row out of range");
  for (Index j : iu_)
    if (j < 0 || j >= nv_) throw std::invalid_argument("hybrid: a passive index out of range");
  N_.setZero(nv_, ni_);
  Nprev_ = Nref_;
}

// The sign of det of the reduced block Phi_u Q_ref on the mode rows (tracking.signature).
int ChainKernel::idle_signature(const MatrixXd &P) {
  for (Index i = 0; i < rank_; ++i)
    for (Index j = 0; j < rank_; ++j) {
      double sum = 0.0;
      for (Index k = 0; k < nu_; ++k)
        sum += P(mode_rows_[static_cast<size_t>(i)], iu_[static_cast<size_t>(k)]) * Qref_(k, j);
      Pm_(i, j) = sum;
    }
  lu_w_.compute(Pm_);
  const double d = lu_w_.determinant();  // 0 where singular
  if (!std::isfinite(d)) return 0;
  return (d > 0.0) - (d < 0.0);
}

// The thin SVD of Phi_u (split already done): the truncated pseudo-inverse's factors.
static Eigen::JacobiSVD<MatrixXd> thin_svd(const MatrixXd &Pu) {
  return Eigen::JacobiSVD<MatrixXd>(Pu, Eigen::ComputeThinU | Eigen::ComputeThinV);
}

// Phi_u^+ B for a Phi_u (nc, nu) of full row rank nc = nu - ni (no redundant row: the common
// case), by the Householder QR of Phi_u^T = Q R: Phi_u^+ = Q R^-T, the minimum-norm solution
// that the truncated SVD also gives, at a fraction of a Jacobi SVD's cost.
static MatrixXd row_rank_solve(const Eigen::HouseholderQR<MatrixXd> &qr, const MatrixXd &B) {
  const Index m = B.rows(), n = qr.matrixQR().rows();
  MatrixXd Y = MatrixXd::Zero(n, B.cols());
  Y.topRows(m) = qr.matrixQR().topRows(m).triangularView<Eigen::Upper>().transpose().solve(B);
  return qr.householderQ() * Y;
}

// X = Phi_u^+ Phi_a truncated at rank nu - ni (tracking.tangent); false if not finite.
bool ChainKernel::idle_tangent(const MatrixXd &P) {
  split(P);
  if (nc_ == rank_) {
    X_ = row_rank_solve(Eigen::HouseholderQR<MatrixXd>(Pu_.transpose()), Pa_);
    return X_.allFinite();
  }
  const auto svd = thin_svd(Pu_);
  const auto &s = svd.singularValues();
  X_ = svd.matrixV().leftCols(rank_) *
       (s.head(rank_).cwiseInverse().asDiagonal() *
        (svd.matrixU().leftCols(rank_).transpose() * Pa_));
  return X_.allFinite();
}

// Newton's minimum-norm step (_linalg.minimum_norm at rank nu - ni): dv_u = -Phi_u^+ r.
void ChainKernel::idle_step(VectorXd &dv) {
  VectorXd x;
  if (nc_ == rank_) {
    x = row_rank_solve(Eigen::HouseholderQR<MatrixXd>(Pu_.transpose()), r_);
  } else {
    const auto svd = thin_svd(Pu_);
    const auto &s = svd.singularValues();
    x = svd.matrixV().leftCols(rank_) *
        (svd.matrixU().leftCols(rank_).transpose() * r_).cwiseQuotient(s.head(rank_));
  }
  if (!x.allFinite()) throw KernelFallback("a Newton step that does not exist");
  for (Index j = 0; j < nu_; ++j) dv[iu_[static_cast<size_t>(j)]] = -x[j];
}

// inv_ = Phi_u^+ truncated at rank nu - ni (MinimumNormFactor), N_ the idle basis turned to
// Nprev_, X_ = inv_ Phi_a; at P_. Python's refusals (a condition number above its threshold,
// a rank above nu - ni) and warnings (above NEAR_SINGULAR) are handed back.
void ChainKernel::idle_factor() {
  lu_only_ = false;  // the solves go by inv_
  split(P_);
  MatrixXd null(nu_, ni_);
  const double inf = std::numeric_limits<double>::infinity();
  if (nc_ == rank_) {  // full row rank: QR of Phi_u^T; its 2-norm condition from R^T R
    const Eigen::HouseholderQR<MatrixXd> qr(Pu_.transpose());
    const MatrixXd R = qr.matrixQR().topRows(nc_).triangularView<Eigen::Upper>();
    const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(R.transpose() * R,
                                                      Eigen::EigenvaluesOnly);
    const VectorXd &w = eig.eigenvalues();  // s^2, ascending; accurate far above cond 1e8
    const double cond = w[0] > 0.0 ? std::sqrt(w[w.size() - 1] / w[0]) : inf;
    if (eig.info() != Eigen::Success || !(cond <= near_))
      throw KernelFallback("Phi_u is near singular");
    inv_ = row_rank_solve(qr, MatrixXd::Identity(nc_, nc_));
    null = (qr.householderQ() * MatrixXd::Identity(nu_, nu_)).rightCols(ni_);
  } else {
    const Eigen::JacobiSVD<MatrixXd> svd(Pu_, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const auto &s = svd.singularValues();
    const double cond = s[rank_ - 1] > 0.0 ? s[0] / s[rank_ - 1] : inf;
    if (!(cond <= near_)) throw KernelFallback("Phi_u is near singular");
    if (s.size() > rank_ && !(s[rank_] <= kMargin * kIdleRank * s[0]))
      throw KernelFallback("the idle coordinates may not be free here");
    const MatrixXd &V = svd.matrixV();
    inv_ = V.leftCols(rank_) * s.head(rank_).cwiseInverse().asDiagonal() *
           svd.matrixU().leftCols(rank_).transpose();
    null = V.rightCols(ni_);
  }
  if (nc_ != nu_) {  // sample.rates: Phi_a in the range of Phi_u (rows beyond the rank)
    const MatrixXd Mx = inv_ * P_;
    if (!((P_ - Pu_ * Mx).cwiseAbs().maxCoeff() <= kConsistency))
      throw KernelFallback("the closures constrain the actuated joints here");
  }
  X_ = inv_ * Pa_;
  have_x_ = true;
  // N: the null space of Phi_u, turned within its span to be closest to Nprev_ (idle.aligned)
  N_.setZero();
  for (Index j = 0; j < nu_; ++j) N_.row(iu_[static_cast<size_t>(j)]) = null.row(j);
  const Eigen::JacobiSVD<MatrixXd> turn(N_.transpose() * Nprev_,
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(turn.singularValues()[ni_ - 1] >= kAlignMin))
    throw KernelFallback("the idle basis turned too far from the previous one");
  N_ = N_ * (turn.matrixU() * turn.matrixV().transpose());
}

// ddq_ = [ddqa; -Phi_u^+ (Phi_a ddqa + gamma)] at the current dq_ (hybrid._particular).
void ChainKernel::idle_particular(const VectorXd &ddqa) {
  ddq_.setZero();
  for (Index i = 0; i < na_; ++i) ddq_[ia_[static_cast<size_t>(i)]] = ddqa[i];
  pinocchio::forwardKinematics(model, data, q_, dq_, ddq_);
  rows.acceleration(model, data, q_, dq_, ddq_, e_);
  const VectorXd ddu = -(inv_ * e_);
  for (Index j = 0; j < nu_; ++j) ddq_[iu_[static_cast<size_t>(j)]] = ddu[j];
}

// The least-norm y of A y = b for the small symmetric positive semi-definite A
// (hybrid._solve_sym: eigenvalues above kEigenCut of the largest); eigenvalues near the cut
// are handed back, as rounding could keep one on one path and drop it on the other.
static VectorXd solve_sym(const MatrixXd &A, const VectorXd &b) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(0.5 * (A + A.transpose()));
  if (eig.info() != Eigen::Success) throw KernelFallback("no eigenvalues of N^T M N");
  const VectorXd &w = eig.eigenvalues();
  const double cut = kEigenCut * std::max(w[w.size() - 1], 1e-300);
  const VectorXd c = eig.eigenvectors().transpose() * b;
  VectorXd z = VectorXd::Zero(w.size());
  for (Index i = 0; i < w.size(); ++i) {
    if (w[i] > cut / kCutBand && w[i] <= cut * kCutBand)
      throw KernelFallback("an idle inertia at the cut of the hybrid solve");
    if (w[i] > cut) z[i] = c[i] / w[i];
  }
  return eig.eigenvectors() * z;
}

// tau_a at the closed q_ (P_ holds Phi there) of the hybrid dynamics: dq_ = L dqa (+ N dqi
// if ``given``), ddq_ with no force along the idle directions; Nprev_ becomes N_.
void ChainKernel::hybrid_at(const VectorXd &dqa, const VectorXd &ddqa, const VectorXd &dqi,
                            bool given, Eigen::Ref<VectorXd> tau) {
  idle_factor();
  rates(dqa, ddqa);
  if (given) {  // hybrid._general_rates: the idle velocities, then ddq0 at that dq
    dq_.noalias() += N_ * dqi;
    idle_particular(ddqa);
  }
  pinocchio::crba(model, data, q_);
  MatrixXd Mq = data.M;
  Mq.triangularView<Eigen::StrictlyLower>() = Mq.transpose();
  const VectorXd w0 = pinocchio::rnea(model, data, q_, dq_, ddq_);
  VectorXd wu(nu_);
  for (Index j = 0; j < nu_; ++j) wu[j] = w0[iu_[static_cast<size_t>(j)]];
  // the force along N as N_u^T (w_u - Phi_u^T Phi_u^+T w_u) (hybrid._hybrid_parts): N's
  // round-off multiplies what the closures do not carry, which keeps a tiny spin at round-off
  wu -= Pu_.transpose() * (inv_.transpose() * wu);
  MatrixXd Nu(nu_, ni_);
  for (Index j = 0; j < nu_; ++j) Nu.row(j) = N_.row(iu_[static_cast<size_t>(j)]);
  const MatrixXd MN = Mq * N_;
  const VectorXd y = solve_sym(N_.transpose() * MN, -(Nu.transpose() * wu));
  ddq_.noalias() += N_ * y;
  VectorXd tree = w0;
  tree.noalias() += MN * y;
  project(tree, tau);
  Nprev_ = N_;
}

// A motion (N, na) from a closed start q0 (nq,), as inverse_motion, with the idle velocities
// DQI (N, ni) if ``given``: tau_a (N, na). The idle basis starts from the reference's.
MatrixXd ChainKernel::hybrid_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                                    const MatrixXd &DDQA, const MatrixXd &DQI, bool given,
                                    bool first) {
  const Index n = QA.rows();
  if (QA.cols() != na_ || DQA.rows() != n || DQA.cols() != na_ || DDQA.rows() != n ||
      DDQA.cols() != na_ || DQI.rows() != n || DQI.cols() != ni_ || q0.size() != model.nq)
    throw std::invalid_argument("hybrid_motion: q0 (nq,), QA, DQA, DDQA (N, na), DQI (N, ni)");
  MatrixXd tau(n, na_);
  VectorXd t(na_);
  q_ = q0;
  Nprev_ = Nref_;
  bool known = false;
  for (Index k = 0; k < n; ++k) {
    qa_k_ = QA.row(k).transpose();  // kept: no temporary per sample
    follow(qa_k_, first && k == 0, known);
    hybrid_at(DQA.row(k).transpose(), DDQA.row(k).transpose(), DQI.row(k).transpose(), given,
              t);
    tau.row(k) = t.transpose();
    known = true;  // P_, X_ (from idle_factor) and sig_ belong to q_
  }
  return tau;
}

// One sample from a closed start q0 (nq,), by continuation (first) or one step: tau_a (na,).
VectorXd ChainKernel::hybrid_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                                  const VectorXd &ddqa, const VectorXd &dqi, bool given,
                                  bool first) {
  if (q0.size() != model.nq || qa.size() != na_ || dqa.size() != na_ || ddqa.size() != na_ ||
      dqi.size() != ni_)
    throw std::invalid_argument("hybrid_from: q0 (nq,), qa, dqa, ddqa (na,), dqi (ni,)");
  q_ = q0;
  Nprev_ = Nref_;
  follow(qa, first, false);
  VectorXd tau(na_);
  hybrid_at(dqa, ddqa, dqi, given, tau);
  return tau;
}

// ------------------------------------------------------------------ redundant actuation
// (noc.model.driven, hybrid._general_forces): dof - ni = driven_ < na actuated joints drive
// the motion. The completion holds the drivers only (the view's kernel, whose passive joints
// include the other actuated ones) and checks the others; the given rates must keep the
// closures; tau_a is the least (weighted) norm solution of (S B)^T tau_a = B^T w, B an
// orthonormal basis of null(Phi) and w = rnea(q, dq, ddq).

namespace {
constexpr double kQaConsistent = 1e-8;  // driven.CONSISTENT [m or rad]
constexpr double kRateConsistent = 1e-8;  // hybrid.CONSISTENT, relative to max(1, |rate|)
constexpr double kRankRtol = 1e-9;       // idle._RANK_RTOL: null_basis's rank
constexpr double kGap = 1e-3;            // the rank of S B: its cut well inside a gap

// The largest 2-norm of a 3-row block of r (nc,): at least the largest |entry| of r in any
// rotation of the blocks (the public rows of {B} are R1 times the c1 rows per block).
double block_norm(const VectorXd &r) {
  double worst = 0.0;
  for (Index i = 0; i + 3 <= r.size(); i += 3) worst = std::max(worst, r.segment<3>(i).norm());
  return worst;
}
}  // namespace

// drivers (dof - ni,): positions into the actuated joints that drive (analysis.drivers).
void ChainKernel::set_redundant(const VectorXd &drivers, Index driven) {
  if (ni_ || driven < 1 || driven >= na_ || drivers.size() != driven || nc_ % 3 != 0)
    throw std::invalid_argument("set_redundant: drivers (dof,) of the na actuated joints");
  std::vector<Index> given = indices(drivers);
  std::vector<bool> is_driver(static_cast<size_t>(na_), false);
  for (Index d : given) {  // checked before anything is kept: a refused call changes nothing
    if (d < 0 || d >= na_ || is_driver[static_cast<size_t>(d)])
      throw std::invalid_argument("set_redundant: a driver out of range or repeated");
    is_driver[static_cast<size_t>(d)] = true;
  }
  drivers_.swap(given);
  is_driver_.swap(is_driver);
  driven_ = driven;
  internal_ = true;
}

// One sample from the closed q_ (the previous sample's, or the start): the completion on
// ``view`` (by continuation if ``first``), the checks, and tau_a with D = w^-1/2 (na,).
void ChainKernel::redundant_at(ChainKernel &view, const VectorXd &qa, const VectorXd &dqa,
                               const VectorXd &ddqa, const VectorXd &D, bool first,
                               Eigen::Ref<VectorXd> tau) {
  VectorXd qd(driven_);
  for (Index i = 0; i < driven_; ++i) qd[i] = qa[drivers_[static_cast<size_t>(i)]];
  view.q_ = q_;
  view.follow(qd, first, false);  // follow_driven: the previous P, X and sign are not reused
  q_ = view.q_;
  for (Index i = 0; i < na_; ++i) {
    const Index j = iqa_[static_cast<size_t>(i)];
    if (!is_driver_[static_cast<size_t>(i)] &&
        !(std::abs(q_[j] - qa[i]) <= kMargin * kQaConsistent))
      throw KernelFallback("the redundantly actuated qa may not keep the closures");
    q_[j] = qa[i];  // driven.follow_driven: the given qa, with Phi of the completion's q
  }
  P_ = view.P_;
  factor();
  rates(dqa, ddqa);
  // hybrid._consistent: |Phi dq| and |Phi ddq + gamma| (the anchors' errors at ddq)
  const double scale_v = std::max(1.0, dq_.cwiseAbs().maxCoeff());
  if (!(block_norm(P_ * dq_) <= kMargin * kRateConsistent * scale_v))
    throw KernelFallback("the redundantly actuated dqa may not keep the closures");
  pinocchio::forwardKinematics(model, data, q_, dq_, ddq_);
  rows.acceleration(model, data, q_, dq_, ddq_, e_);
  const double scale_a = std::max(1.0, ddq_.cwiseAbs().maxCoeff());
  if (!(block_norm(e_) <= kMargin * kRateConsistent * scale_a))
    throw KernelFallback("the redundantly actuated ddqa may not keep the closures");
  const VectorXd w = pinocchio::rnea(model, data, q_, dq_, ddq_);
  // B: null(Phi) by the SVD (idle.null_basis), its rank decided away from the cut
  const Eigen::JacobiSVD<MatrixXd> svd(P_, Eigen::ComputeFullV);
  const auto &s = svd.singularValues();
  Index rank = 0;
  for (Index i = 0; i < s.size(); ++i) {
    if (s[i] > kCutBand * kRankRtol * s[0]) ++rank;
    else if (s[i] > kRankRtol * s[0] / kCutBand)
      throw KernelFallback("the rank of Phi is at its cut");
  }
  const MatrixXd B = svd.matrixV().rightCols(nv_ - rank);
  MatrixXd A(B.cols(), na_);  // (S B)^T D
  for (Index i = 0; i < na_; ++i) A.col(i) = B.row(ia_[static_cast<size_t>(i)]).transpose() * D[i];
  if (A.rows() < driven_) throw KernelFallback("fewer driven motions than expected");
  const Eigen::JacobiSVD<MatrixXd> sa(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto &sv = sa.singularValues();
  if (!(sv[driven_ - 1] > 0.0) ||
      (sv.size() > driven_ && !(sv[driven_] <= kGap * sv[driven_ - 1])))
    throw KernelFallback("the driven motions are not told apart here");
  const VectorXd c = (sa.matrixU().leftCols(driven_).transpose() * (B.transpose() * w))
                         .cwiseQuotient(sv.head(driven_));
  tau = D.cwiseProduct(sa.matrixV().leftCols(driven_) * c);
  if (!tau.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw KernelFallback("a result overflows");
}

// A motion (N, na) of a redundantly actuated chain from a closed start q0 (nq,): tau_a
// (N, na), the least (weighted) norm forces; D (na,) = actuator_weights^-1/2 (or ones).
MatrixXd ChainKernel::redundant_motion(ChainKernel &view, const VectorXd &q0,
                                       const MatrixXd &QA, const MatrixXd &DQA,
                                       const MatrixXd &DDQA, const VectorXd &D, bool first) {
  const Index n = QA.rows();
  if (!internal_ || QA.cols() != na_ || DQA.rows() != n || DQA.cols() != na_ ||
      DDQA.rows() != n || DDQA.cols() != na_ || D.size() != na_ || q0.size() != model.nq ||
      view.nq() != model.nq || view.nc_ != nc_ || view.na_ != driven_)
    throw std::invalid_argument(
        "redundant_motion: the view's kernel, q0 (nq,), QA, DQA, DDQA (N, na), D (na,)");
  MatrixXd tau(n, na_);
  VectorXd t(na_);
  q_ = q0;
  for (Index k = 0; k < n; ++k) {
    redundant_at(view, QA.row(k).transpose(), DQA.row(k).transpose(),
                 DDQA.row(k).transpose(), D, first && k == 0, t);
    tau.row(k) = t.transpose();
  }
  return tau;
}

}  // namespace noc_kernel
