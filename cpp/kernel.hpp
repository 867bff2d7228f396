// noc._kernel: the compiled per-sample closed-chain dynamics of noc (ChainKernel).
//
// One ChainKernel per chain (and per chain.model object), built by noc.compiled.chains.
// It references the caller's pin.Model (no copy) and keeps its own pin.Data, the closure rows
// (ClosureRows) and every work array. The Python layer validates the inputs and keeps the API
// and the errors; whatever the Python path would not accept at once, the kernel hands back by
// throwing KernelFallback, and the call then reruns on the Python path.
//
// Headers: common.hpp (the includes, names, KernelFallback and constants every part
// shares, and the small products), rows.hpp (ClosureRows), kinematics.hpp (the closure
// pass's kinematics by hand), small_lu.hpp (the small LU), threads.hpp, this one.
// Files: rows.cpp and rows_kinds.cpp (the closure rows of every kind and of the couplings:
// residual, Phi, acceleration), completion.cpp (Newton and the tracking of
// noc.model.tracking), inverse.cpp (the complement and inverse dynamics), blocks.cpp (Phi_u
// by independent blocks), forward.cpp (forward dynamics, the joint-space model), hybrid.cpp
// (idle coordinates, redundant actuation), kinematics.cpp (data.oMi and data.J by hand),
// passes.cpp (one kinematic pass for the inverse dynamics), noc_method.cpp (eq. 30), regressor.cpp, lean.cpp
// (the lean one-sample entry), threads.hpp (batches on threads), module.cpp (the
// Boost.Python bindings). Further algorithms add their own .cpp file, their members in their
// own section of ChainKernel below, and their .def lines in module.cpp.
#pragma once

#include "kinematics.hpp"
#include "rows.hpp"
#include "small_lu.hpp"

namespace noc_kernel {

struct ChainKernel;
// The closure rows alone, for the tests (rows_kinds.cpp; sizes checked): (r (nc,), Phi (nc, nv))
// at a normalized q (nq,), and Phi ddq + gamma (nc,) at (q, dq, ddq).
bp::tuple closure_rows(ChainKernel &kernel, const VectorXd &q);
VectorXd closure_accelerations(ChainKernel &kernel, const VectorXd &q, const VectorXd &dq,
                               const VectorXd &ddq);

struct ChainKernel {
  // model: the chain's pin.Model (referenced, not copied); rows: see ClosureRows;
  // idx_a, idx_u: velocity indices; idx_qa: configuration indices of the actuated joints;
  // mode_rows: the rows of Phi whose block of Phi_u decides the mode (tracking.signature);
  // hybrid: the idle coordinates (setup_hybrid), empty without.
  ChainKernel(bp::object model, const bp::tuple &rows, const VectorXd &idx_a,
              const VectorXd &idx_u, const VectorXd &idx_qa, const VectorXd &mode_rows,
              double tol, int max_iter, double near_singular,
              const bp::tuple &hybrid = bp::tuple());

  Index nq() const { return model.nq; }

  // --- completion.cpp: the closure pass, Newton and the tracking ---
  // r_, P_ at q: one kinematics() and the closure rows.
  void evaluate(const VectorXd &q, VectorXd &r, MatrixXd &P);
  // data.oMi and data.J at q: hand_ (kinematics.cpp) where hand_on_, else
  // computeJointJacobians.
  void kinematics(const VectorXd &q);
  void split(const MatrixXd &P);     // Pu_, Pa_ from P
  int signature(const MatrixXd &P);  // the sign of det of the mode block of Phi_u
  bool tangent(const MatrixXd &P);   // X_ = Phi_u^-1 Phi_a; false if singular
  bool newton(const VectorXd &qa, VectorXd &q);
  void step_into(VectorXd &dv);
  void follow(const VectorXd &qa, bool first, bool known);
  bool closes(const VectorXd &q);
  // The rows of Q (N, nq) normalised on the chain's manifold (pinocchio::normalize), each
  // first checked to be normalised to 1e-10 (ClosedChain._closed_form's test); a row that is
  // not, or Q of the wrong width, is handed back: the Python path reports it.
  MatrixXd normalized_rows(const MatrixXd &Q) const;
  VectorXd last_q() const { return q_; }

  // --- inverse.cpp: the complement and inverse dynamics (method fast) ---
  // Phi_u factored at P_ with the condition checks (lu_only_: by lu_ alone; else inv_ (nu,
  // nc), a left inverse); X_ = Phi_u^+ Phi_a. The solves with it: passive_solve.
  void factor();
  void ensure_x();  // X_ of factor()'s LU, where it left it unsolved (x_lazy_)
  template <class Dense>  // VectorXd or MatrixXd (instantiated in inverse.cpp)
  void passive_solve(const Dense &B, Dense &out) const;                  // Phi_u^+ B
  void passive_solve_transpose(const VectorXd &c, VectorXd &out);        // Phi_u^+T c
  // dq_, ddq_ from dqa, ddqa at the factored q_ (one forwardKinematics(q_, dq_, ddq_)).
  void rates(const CRef &dqa, const CRef &ddqa);
  void inverse_at(const CRef &dqa, const CRef &ddqa, Eigen::Ref<VectorXd> tau);
  // tau_a = L^T tree at the factored q_ (the overflow check of every inverse result).
  void project(const VectorXd &tree, Eigen::Ref<VectorXd> tau);
  VectorXd inverse_closed(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa);
  MatrixXd inverse_closed_batch(const MatrixXd &Q, const MatrixXd &DQA, const MatrixXd &DDQA,
                                double accepted);
  MatrixXd inverse_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                          const MatrixXd &DDQA, bool first);
  VectorXd inverse_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                        const VectorXd &ddqa, bool first);
  VectorXd inverse_closed_checked(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                                  double accepted);

  // --- shared state ---
  bp::object model_obj;  // the caller's pin.Model, kept alive: no copy, its edits seen
  const Model &model;
  Data data;
  HandKinematics hand_;
  bool hand_on_ = false;  // hand_ in use (the joints allow it; settable off for the tests)
  ClosureRows rows;
  std::vector<Index> ia_, iu_, iqa_, mode_rows_;
  double tol_;
  int max_iter_;
  double near_;
  Index nv_ = 0, na_ = 0, nu_ = 0, nc_ = 0;
  VectorXd r_, r_new_, dv_, dq_, ddq_, e_, q_, q_pred_, q_new_, q_try_;
  MatrixXd P_, P_new_, Pu_, Pa_, Pm_, inv_, X_;
  VectorXd wc_, wu_, ws_;  // work vectors (nc,), (nu,), (nu,) of rates(), project()
  // Phi_u's LU (nc = nu) or its normal matrix's in factor(); lu_w_ the completion's (the mode
  // block, the tangent, the Newton step); G_ a normal matrix, Gi_ its inverse, Mx_ (nu, nv)
  // and Gap_ (nc, nv) the range check's work, x_ (nu,) the Newton step: sized once per
  // kernel, no allocation per sample
  SmallLU lu_, lu_w_;
  MatrixXd G_, Gi_, Mx_, Gap_;
  VectorXd x_;
  // follow()'s work: Phi at q_, qa at q_, the step to qa, a target, its qa step, -X dqa, and
  // the corrector's jump (nv,)
  MatrixXd P_keep_;
  VectorXd qa0_, delta_, target_, dqa_, du_, jump_;
  VectorXd qa_k_, dvh_;  // a motion's sample qa (the loops'), newton()'s shortened step
  bool have_x_ = false;
  bool lu_only_ = false;  // factor() left Phi_u in lu_ alone: inv_ is not formed
  bool x_lazy_ = false;   // and X_ not solved yet (have_x_ true: ensure_x solves it)
  int sig_ = 0;

  // --- forward dynamics and the joint-space model (forward.cpp) ---
  // op: kForwardFast (ddqa, (na,), from I = L^T crba L and the rnea bias), kForwardNoc (ddqa
  // from the joint-space model) or kJointSpace ([I; C] row-major, tau_g, q, dq). The entries
  // take dqa and tau_a per sample (tau_a ignored by kJointSpace) and complete q as the
  // inverse_* entries do: a closed form checked, one sample from a start, or a motion.
  static constexpr int kForwardFast = 0, kForwardNoc = 1, kJointSpace = 2;
  Index dynamics_width(int op) const;  // the entries of one sample's result
  void check_sizes(int op, Index n, Index rows_dqa, Index cols_dqa, Index rows_tau,
                   Index cols_tau) const;
  void complement();        // L_ from X_
  void mass();              // M_ = crba(q_), both triangles
  void inertia_of_mass();   // I_ = L_^T M_ L_, symmetrised
  void solve_inertia(const VectorXd &rhs, Eigen::Ref<VectorXd> out);
  void joint_space_at(const CRef &dqa);  // I_, C_, g_, dq_ at the factored q_
  void dynamics_at(int op, const CRef &dqa, const CRef &tau, Eigen::Ref<VectorXd> out);
  VectorXd dynamics_closed(int op, const VectorXd &q, const VectorXd &dqa, const VectorXd &tau,
                           double accepted);
  MatrixXd dynamics_closed_batch(int op, const MatrixXd &Q, const MatrixXd &DQA,
                                 const MatrixXd &TAU, double accepted);
  VectorXd dynamics_from(int op, const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                         const VectorXd &tau, bool first);
  MatrixXd dynamics_motion(int op, const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                           const MatrixXd &TAU, bool first);
  MatrixXd L_, Ld_, M_, ML_, I_, C_, D_, W_, Yw_, DL_;  // C_ (na, na); D_ .. DL_ L_dot's work
  VectorXd g_, zero_, bias_;
  Eigen::LLT<MatrixXd> llt_;

  // --- idle coordinates and redundant actuation (hybrid.cpp) ---
  // With ni_ > 0 (idle spins), Phi_u has rank rank_ = nu - ni: the completion's signature,
  // tangent and Newton step are the minimum-norm ones of noc.model.idle (hooks in
  // completion.cpp), and hybrid_at replaces inverse_at.
  void setup_hybrid(const bp::tuple &hybrid);
  int idle_signature(const MatrixXd &P);
  bool idle_tangent(const MatrixXd &P);
  void idle_step(VectorXd &dv);      // Pu_, r_ of the pass at hand
  void idle_factor();                // inv_ (truncated pseudo-inverse), X_, N_ at P_
  void idle_particular(const VectorXd &ddqa);
  void hybrid_at(const VectorXd &dqa, const VectorXd &ddqa, const VectorXd &dqi, bool given,
                 Eigen::Ref<VectorXd> tau);
  MatrixXd hybrid_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                         const MatrixXd &DDQA, const MatrixXd &DQI, bool given, bool first);
  VectorXd hybrid_from(const VectorXd &q0, const VectorXd &qa, const VectorXd &dqa,
                       const VectorXd &ddqa, const VectorXd &dqi, bool given, bool first);
  Index ni_ = 0, rank_ = 0;
  MatrixXd Qref_, Nref_, N_, Nprev_;  // Q_ref (nu, rank), N_ref, N, previous N (nv, ni)
  // Redundant actuation (no idle coordinate): the completion runs on the kernel of the
  // chain's driven view (noc.model.driven), the dynamics on this one.
  void set_redundant(const VectorXd &drivers, Index driven);
  void redundant_at(ChainKernel &view, const VectorXd &qa, const VectorXd &dqa,
                    const VectorXd &ddqa, const VectorXd &D, bool first,
                    Eigen::Ref<VectorXd> tau);
  MatrixXd redundant_motion(ChainKernel &view, const VectorXd &q0, const MatrixXd &QA,
                            const MatrixXd &DQA, const MatrixXd &DDQA, const VectorXd &D,
                            bool first);
  bool internal_ = false;
  Index driven_ = 0;
  std::vector<Index> drivers_;
  std::vector<bool> is_driver_;

  // --- Phi_u by blocks (blocks.cpp) ---
  // The loops that share no passive joint give Phi_u a block-diagonal structure (after a
  // permutation): a block is the rows of closures linked through passive columns, and those
  // columns. With two blocks or more (and no idle coordinate), factor(), tangent(),
  // step_into() and signature() work block by block, so that their cost grows with the
  // blocks' sizes instead of the cube of nu; the 1-norm condition numbers are the same
  // (a block-diagonal matrix's 1-norm is its blocks' largest). The structure is the
  // closures' (which columns their rows can touch: a point's or a weld's exclusive
  // columns, another kind's joints' supports, a coupling's joints), fixed per chain.
  struct Block {
    std::vector<Index> rows;  // rows of Phi
    std::vector<Index> cols;  // positions in iu_ (columns of Phi_u)
    MatrixXd Pu, G, inv;      // work: Phi_u's block, its normal matrix, its left inverse
    MatrixXd Pb, Ab, Xb;      // work: the block's rows of Phi and Phi_a, its rows of X
    SmallLU lu;               // work: Pu's or G's LU
    VectorXd rb, xb;          // work: the block's rows of r, its rows of a Newton step
  };
  void setup_blocks();
  bool blocked() const { return blocks_.size() > 1 && ni_ == 0; }
  void gather_block(Block &b);         // b.Pu from Pu_
  void block_factor();                 // factor() by blocks: inv_, X_, the checks
  bool block_tangent();                // tangent() by blocks
  void block_step(VectorXd &x);        // step_into()'s x by blocks (r_ at Pu_)
  int block_signature(const MatrixXd &P);
  std::vector<Block> blocks_;

  // --- method noc, the regressor and the threads (noc_method.cpp, regressor.cpp) ---
  // literal_: inverse_at takes the tree's joint forces from the body-by-body eq. 30
  // (literal_tree) instead of rnea; noc.compiled.noc_method sets it around a call.
  bool literal_ = false;
  // K^T (M t_dot + Omega M t - w_g) (nv,) at q_, dq_, ddq_, into tree_lit_.
  const VectorXd &literal_tree();
  // Y_a^T (10 n_bodies, na), Y_a = L^T computeJointTorqueRegressor at the closed q_ (P_
  // there); the batches return the samples' Y_a^T side by side, (10 n_bodies, N na).
  void regressor_at(const VectorXd &dqa, const VectorXd &ddqa, Eigen::Ref<MatrixXd> YT);
  MatrixXd regressor_closed_batch(const MatrixXd &Q, const MatrixXd &DQA,
                                  const MatrixXd &DDQA, double accepted);
  MatrixXd regressor_motion(const VectorXd &q0, const MatrixXd &QA, const MatrixXd &DQA,
                            const MatrixXd &DDQA, bool first);
  // regressor_at by the world pass (where world_: no computeJointTorqueRegressor), body by
  // body from the complement's twists and each body's regressor (regressor.cpp)
  void regressor_world(Eigen::Ref<MatrixXd> YT);
  VectorXd tree_lit_;
  MatrixXd Yu_, Lrow_;
  // threads_: the threads a batch of independent samples may use (parallel() in threads.hpp;
  // noc.compiled.threads sets it from NOC_KERNEL_THREADS); last_threads_: what the last
  // such batch used.
  int threads_ = 1, last_threads_ = 1;

  // --- one kinematic pass for the inverse dynamics (passes.cpp) ---
  // world_: every joint's motion subspace is constant in its own frame (no bias term), so
  // that rates() and inverse_at() take the twists, accelerations and joint forces from the
  // closure pass's world Jacobian (world_motion, world_tree) instead of forwardKinematics and
  // rnea. q_data_: the q of data.J and data.oMi (evaluate() sets it; empty: unknown).
  void setup_world();
  void jacobians_at_q();                                     // data.J, data.oMi at q_
  void world_twists(const VectorXd &dq);                     // ov_ (and J_i dq_i in inc_)
  void world_motion(const VectorXd &dq, const VectorXd &ddq);  // ov_, oa_; data.v, data.a: read_
  const VectorXd &world_tree(const VectorXd &ddq);           // rnea(q_, dq_, ddq)
  // data.ov and data.dJ at (q_, dq) (computeJointJacobiansTimeVariation's), for L_dot
  void world_rates(const VectorXd &dq);
  // I_, C_, g_ of eq. 32 body by body from T_i = K_i L, T_i_dot = K_i_dot L + K_i L_dot at
  // the centres of mass (noc.sample.bodies.BodyTerms.joint_space_model), after world_rates
  void joint_space_bodies();
  bool world_ = false, world_ok_ = false;  // in use; allowed by the joints
  // (6, njoints), fixed-size columns: twists, accelerations, ov x J dq, forces
  Eigen::Matrix<double, 6, Eigen::Dynamic> ov_, oa_, inc_, of_;
  // (6, na), fixed-size columns: a body's T, T_dot, M T, M T_dot + Omega M T
  Eigen::Matrix<double, 6, Eigen::Dynamic> Tb_, Tdb_, MTb_, Gb_;
  VectorXd tree_w_, q_data_;
  std::vector<bool> read_;  // per joint: a closure's acceleration row reads its data.v, data.a

  // --- the lean one-sample entries (lean.cpp, by the packaging and speed work) ---
  // One sample at a closed form's q (nq,) that Python did not check: sizes, finiteness and
  // (on a manifold) normalisation checked here (lean_q), a residual above ``accepted``
  // handed back. inverse_lean: tau_a (na,); dynamics_lean: dynamics_closed's row.
  VectorXd lean_q(const VectorXd &q) const;
  VectorXd inverse_lean(const VectorXd &q, const VectorXd &dqa, const VectorXd &ddqa,
                        double accepted);
  VectorXd dynamics_lean(int op, const VectorXd &q, const VectorXd &dqa, const VectorXd &tau,
                         double accepted);
  // One sample tracked from a guess (nq,) that Python did not check (guess_start: its size,
  // finiteness, normalisation and closure here; one that does not close is handed back):
  // inverse_guess tau_a (na,), dynamics_guess dynamics_from's row.
  void guess_start(const VectorXd &guess);
  // --- a native closed form (lean.cpp): a completion's compiled C function ---
  // long long f(const double *qa, double *q, const double *context): q (nq,) of qa (na,),
  // 0 on success (anything else declines: the sample is handed back). It must be
  // thread-safe (a batch may call it on several threads) and give the completion's own q.
  // set_native keeps the function's address, a copy of its context and a reference to the
  // object that owns the compiled code (kept alive with the kernel).
  using NativeCompletion = long long (*)(const double *, double *, const double *);
  void set_native(std::uintptr_t address, const VectorXd &context, bp::object owner);
  bool has_native() const { return native_ != nullptr; }
  void native_q(const CRef &qa, VectorXd &q) const;  // checked and normalised as lean_q
  MatrixXd native_rows(const MatrixXd &QA) const;     // Q (N, nq) of QA (N, na)
  VectorXd inverse_native(const VectorXd &qa, const VectorXd &dqa, const VectorXd &ddqa,
                          double accepted);
  VectorXd dynamics_native(int op, const VectorXd &qa, const VectorXd &dqa,
                           const VectorXd &tau, double accepted);
  NativeCompletion native_ = nullptr;
  VectorXd native_ctx_;
  bp::object native_owner_;
  VectorXd inverse_guess(const VectorXd &guess, const VectorXd &qa, const VectorXd &dqa,
                         const VectorXd &ddqa);
  VectorXd dynamics_guess(int op, const VectorXd &guess, const VectorXd &qa, const VectorXd &dqa,
                          const VectorXd &tau);
};

}  // namespace noc_kernel
