// Compiled 3D low level (Digit's, any SpatialParts robot's): the TSID of tsl_rl/control/tsid.py (pinocchio C++ for the rigid-body
// terms, ProxQP dense for the QP) and one HL step of the 3D gait + TSID + 1 kHz MuJoCo ticks
// (tsl_rl/gait3d.py and SpatialCore._hl_step in envs/spatial_core.py), for one world per call.
//
// The Python TSID is the readable reference and the test oracle (tests/test_fast_tsid.py); keep
// the two in step. Called through ctypes (tsl_rl/control/fast_tsid.py); the pinocchio model is
// rebuilt here joint by joint from the Python twin (the wheel ships no MJCF parser that compiles
// without urdfdom), and the MuJoCo model and data are the ones the Python bindings own.
//
// QP: the same formulation as the Python TSID (decision variables nudot and the stance wrenches,
// base dynamics and stance contacts as equalities, torque, toe-motor and wrench-cone rows as
// inequalities), with the two-sided torque rows written once (ProxQP takes l <= C x <= u).
// Two QP solvers, chosen per handle (ft_set_solver; fast_tsid.py sets TSIDConfig.compiled_qp,
// eiquadprog by default): ProxQP's dense solver (0, a new handle's), whose solver per stance mode
// warm-starts from the previous tick's solution, or eiquadprog's Goldfarb-Idnani dual active-set
// method (1, EiquadprogFast), which starts each tick from the unconstrained optimum and solves the
// active set exactly (no warm start to carry).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <proxsuite/proxqp/dense/dense.hpp>
#include <eiquadprog/eiquadprog-fast.hpp>

#include <mujoco/mujoco.h>

extern "C" {
#include "_gait_poly.h"
}

#define FT_MAXV 32   // max velocity dofs
#define FT_MAXU 24   // max actuators
#define FT_MAXDELAY 16  // max actuation delay [ticks]

static double ft_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

#ifdef FT_PROFILE  // section timers (build with -DFT_PROFILE): terms, assembly, QP, whole HL steps
static double ft_prof[4];
#define FT_TIC(k) double ft_t##k = ft_now()
#define FT_TOC(k, slot) ft_prof[slot] += ft_now() - ft_t##k
#else
#define FT_TIC(k)
#define FT_TOC(k, slot)
#endif

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace pin = pinocchio;
namespace pq = proxsuite::proxqp;

extern "C" {

// TSID parameters (mirror: tsl_rl/control/fast_tsid.py FtParams; field order and types must match)
typedef struct {
  double kp_torso, kd_torso, kp_height, kd_height, kp_com, kd_com, kp_swing, kd_swing, kp_posture,
      kd_posture;
  double w_torso, w_height, w_com_xy, w_swing, w_reg, w_reg_wrench;
  double mu, cop_double[2], cop_single[2], f_min, eps_abs, eps_rel;
  double toe_T[4];  // 2x2 row-major: motor torques = toe_T (tau_pitch, tau_roll)
  double toe_motor_limit;
  double limit[FT_MAXU];
  double posture_v[FT_MAXV];  // reduced joint reference [rad] (entries 6..nr-1)
  double w_posture[FT_MAXV];  // posture weight of each reduced coordinate (entries 6..nr-1)
  double G[FT_MAXV * FT_MAXV];  // nv x nr, row-major: v = G nu
  int max_iter, nv, nr, nu, n_toe;
  int foot_frame[2], base_frame;
  int act_r[FT_MAXU];  // reduced index of each actuator
  int q_of_r[FT_MAXV];  // q index of each reduced coordinate (r >= 6)
  int v_of_r[FT_MAXV];  // v index of each reduced coordinate
  int toe_pairs[4];  // (pitch, roll) actuator indices of up to two toe pairs
} FtParams;

// References of one tick (world frame; mirror: FtTargets)
typedef struct {
  double torso_rpy[3], base_height, base_height_rate, com_xy[2];
  double swing_pos[3], swing_vel[3], swing_acc[3], swing_rot[9];  // swing_rot row-major
  int has_com, has_swing, swing_xy_from_com, has_swing_rot;
} FtTargets;

// Per-call result of ft_solve (mirror: FtResult)
typedef struct {
  double wrench[12];  // stance wrenches (force, moment at the sole site, world axes), per foot
  int saturated, fallback, fresh, iterations;
} FtResult;

// Gait parameters of the 3D HL step (mirror: FtGaitParams; tsl_rl.gait.GaitConfig + world ids)
typedef struct {
  double T, clearance, H_nom, z_off, td_min, freeze, v_late, w_filt, dt;
  int torso_body, sole_site[2], foot_geom[2], floor_geom, nu, height_follows_slope;
} FtGaitParams;

// Gait state of one world (mirror: FtGait; tsl_rl.gait3d.Gait3D) + push and actuation delay
typedef struct {
  double t, t_plan, z0, alpha, tan_alpha;
  double cx[6], cy[6];
  double command[4], v_land[2];
  double f_pitch[2], f_dh[2];  // filter (x, v)
  double push_force[3], push_t0, push_t1;
  double swing_rot[9];  // sole orientation on the slope (row-major)
  double queue[FT_MAXDELAY * FT_MAXU];  // torques in flight (ring buffer)
  int stance, n_steps, delay, q_len, q_head, pad;
} FtGait;

// Counters of one HL step (mirror: FtOut)
typedef struct {
  double last_wrench[12];  // the last tick's stance wrenches (when it did not fall back)
  int saturated, non_foot, fallbacks, touchdowns, resetups, solves, last_fallback, pad;
} FtOut;

}  // extern "C"

namespace {

struct Mode {
  int nst = 0, feet[2] = {0, 0}, nx = 0, neq = 0, nin = 0;
  MatrixXd P, A, C, At, Jc, cone, B;
  VectorXd c, b, l, u, acc_c, w0;
  std::unique_ptr<pq::dense::QP<double>> qp;
  // eiquadprog: the one-sided rows CI x + ci0 >= 0 of (l <= C x <= u), and the solution
  std::unique_ptr<eiquadprog::solvers::EiquadprogFast> gi;
  MatrixXd CI;
  VectorXd ci0, ce0, x;
};

// v = G nu with G a column selection plus the joint couplings (dependent row i = ratio x row of
// its source): products with G as selections and a few axpys instead of dense products
struct Coupling {
  int row, col;
  double ratio;
};

struct Tsid {
  std::vector<int> free_v;  // v index of each reduced coordinate
  std::vector<Coupling> couplings;
  pin::Model model;
  std::unique_ptr<pin::Data> data;
  FtParams p{};
  MatrixXd M, Jt, Jtmp, Jbase;
  VectorXd h, rt, wt, a0;
  // QP arrays and solvers per world and stance mode: each world warm-starts from its own last
  // tick (a solver shared by worlds in different states started far from each solution)
  std::vector<std::array<Mode, 3>> worlds;
  bool configured = false;
  int solver = 0;  // 0 ProxQP, 1 eiquadprog (ft_set_solver)
  long n_solves = 0, n_fallbacks = 0, n_resetups = 0;
  double solve_seconds = 0.0;  // wall time inside ft_solve (bench/: the controller alone)
};

// J G (J: rows x nv)
MatrixXd reduce_cols(const Tsid& s, const MatrixXd& J) {
  MatrixXd out = J(Eigen::all, s.free_v);
  for (const Coupling& c : s.couplings) out.col(c.col) += c.ratio * J.col(c.row);
  return out;
}

// G^T X (X: nv x cols)
MatrixXd reduce_rows(const Tsid& s, const MatrixXd& X) {
  MatrixXd out = X(s.free_v, Eigen::all);
  for (const Coupling& c : s.couplings) out.row(c.col) += c.ratio * X.row(c.row);
  return out;
}

pin::SE3 se3_from(const double* p12) {  // rotation row-major (9), translation (3)
  Eigen::Matrix3d R;
  R << p12[0], p12[1], p12[2], p12[3], p12[4], p12[5], p12[6], p12[7], p12[8];
  return pin::SE3(R, Eigen::Vector3d(p12[9], p12[10], p12[11]));
}

void init_mode(Tsid& s, Mode& md, int stance) {
  const FtParams& p = s.p;
  if (stance == 2) {
    md.nst = 2;
    md.feet[0] = 0;
    md.feet[1] = 1;
  } else {
    md.nst = 1;
    md.feet[0] = stance;
  }
  // single support: the wrench w = B nudot + w0 is eliminated through the base dynamics (see
  // ft_solve), so the QP is in nudot alone; double support keeps (nudot, w1, w2)
  md.nx = md.nst == 1 ? p.nr : p.nr + 6 * md.nst;
  md.neq = md.nst == 1 ? 6 : 6 + 6 * md.nst;
  md.nin = p.nu + 2 * p.n_toe + 11 * md.nst;
  md.P = MatrixXd::Zero(md.nx, md.nx);
  md.c = VectorXd::Zero(md.nx);
  md.A = MatrixXd::Zero(md.neq, md.nx);
  md.b = VectorXd::Zero(md.neq);
  md.C = MatrixXd::Zero(md.nin, md.nx);
  md.l = VectorXd::Constant(md.nin, -1e20);
  md.u = VectorXd::Zero(md.nin);
  md.At = MatrixXd::Zero(p.nu, md.nx);
  md.B = MatrixXd::Zero(6, p.nr);
  md.w0 = VectorXd::Zero(6);
  md.Jc = MatrixXd::Zero(6 * md.nst, p.nv);
  md.acc_c = VectorXd::Zero(6 * md.nst);
  double mu = p.mu;
  double cx = stance == 2 ? p.cop_double[0] : p.cop_single[0];
  double cy = stance == 2 ? p.cop_double[1] : p.cop_single[1];
  MatrixXd& C = md.cone;  // wrench cone in the sole frame, rows C w_local <= h
  C = MatrixXd::Zero(11, 6);
  C(0, 2) = -1.0;
  C(1, 0) = 1.0, C(1, 2) = -mu;
  C(2, 0) = -1.0, C(2, 2) = -mu;
  C(3, 1) = 1.0, C(3, 2) = -mu;
  C(4, 1) = -1.0, C(4, 2) = -mu;
  C(5, 3) = 1.0, C(5, 2) = -cy;
  C(6, 3) = -1.0, C(6, 2) = -cy;
  C(7, 4) = 1.0, C(7, 2) = -cx;
  C(8, 4) = -1.0, C(8, 2) = -cx;
  C(9, 5) = 1.0, C(9, 2) = -mu * cy;
  C(10, 5) = -1.0, C(10, 2) = -mu * cy;
  md.qp.reset();
  md.gi.reset();
}

bool finite(const double* x, int n) {
  for (int i = 0; i < n; i++)
    if (!std::isfinite(x[i])) return false;
  return true;
}

// eiquadprog on mode md's QP: the two-sided rows split into one-sided ones (infinite bounds
// dropped), the equalities as A x - b = 0. The solution goes to md.x. Returns success.
bool gi_solve(Tsid& s, Mode& md, bool& fresh, int& iters) {
  const double big = 1e19;
  int n_one = 0;
  for (int i = 0; i < md.nin; i++) n_one += (md.u[i] < big) + (md.l[i] > -big);
  fresh = !md.gi || md.CI.rows() != n_one;
  if (fresh) {
    md.gi = std::make_unique<eiquadprog::solvers::EiquadprogFast>();
    md.gi->reset(md.nx, md.neq, n_one);
    md.gi->setMaxIter(s.p.max_iter);
    md.CI.resize(n_one, md.nx);
    md.ci0.resize(n_one);
    md.x = VectorXd::Zero(md.nx);
  }
  int k = 0;
  for (int i = 0; i < md.nin; i++) {
    if (md.u[i] < big) {  // u - C x >= 0
      md.CI.row(k) = -md.C.row(i);
      md.ci0[k++] = md.u[i];
    }
    if (md.l[i] > -big) {  // C x - l >= 0
      md.CI.row(k) = md.C.row(i);
      md.ci0[k++] = -md.l[i];
    }
  }
  md.ce0 = -md.b;
  auto status = md.gi->solve_quadprog(md.P, md.c, md.A, md.ce0, md.CI, md.ci0, md.x);
  iters = md.gi->getIteratios();
  return status == eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL && md.x.allFinite();
}

// Solve mode md's QP (assembled in md) with the handle's solver; ProxQP warm-starts when its
// solver exists. The solution goes to md.x. Returns success.
bool qp_solve(Tsid& s, Mode& md, bool& fresh, int& iters) {
  if (s.solver == 1) return gi_solve(s, md, fresh, iters);
  fresh = !md.qp;
  try {
    if (fresh) {
#ifndef FT_BACKEND
#define FT_BACKEND Automatic
#endif
      md.qp = std::make_unique<pq::dense::QP<double>>(md.nx, md.neq, md.nin, false,
                                                      pq::DenseBackend::FT_BACKEND);
      auto& st = md.qp->settings;
      st.eps_abs = s.p.eps_abs;
      st.eps_rel = s.p.eps_rel;
      st.max_iter = s.p.max_iter;
      st.verbose = false;
      // ProxQP's infeasibility test (default threshold 1e-4) fired on ~3 % of warm-started solves
      // under exploratory actions whose fresh re-solve then succeeded (424 of 14,400 ticks; 22 at
      // 1e-12, the rest of those max-iteration failures)
      st.eps_primal_inf = 1e-12;
      st.eps_dual_inf = 1e-12;
      st.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      md.qp->init(md.P, md.c, md.A, md.b, md.C, md.l, md.u);
    } else {
      md.qp->update(md.P, md.c, md.A, md.b, md.C, md.l, md.u);
    }
    md.qp->solve();
  } catch (const std::exception&) {
    return false;
  }
  iters = int(md.qp->results.info.iter);
  md.x = md.qp->results.x;
  return md.qp->results.info.status == pq::QPSolverOutput::PROXQP_SOLVED && md.x.allFinite();
}

}  // namespace

extern "C" {

// ------------------------------------------------------------------ model
void* ft_new(double gx, double gy, double gz) {
  Tsid* s = new Tsid();
  s->model.gravity.linear(Eigen::Vector3d(gx, gy, gz));
  return s;
}

void ft_free(void* h) { delete static_cast<Tsid*>(h); }

// type: 0 free-flyer, 1 RX, 2 RY, 3 RZ, 4 revolute about `axis`. inertia: mass, lever (3),
// rotational inertia about the CoM (3x3 row-major). Returns the joint index or -1.
int ft_add_joint(void* h, int parent, int type, const double* axis, const double* placement,
                 const double* inertia, const char* name) {
  Tsid* s = static_cast<Tsid*>(h);
  pin::SE3 M = se3_from(placement);
  pin::JointIndex j;
  switch (type) {
    case 0: j = s->model.addJoint(parent, pin::JointModelFreeFlyer(), M, name); break;
    case 1: j = s->model.addJoint(parent, pin::JointModelRX(), M, name); break;
    case 2: j = s->model.addJoint(parent, pin::JointModelRY(), M, name); break;
    case 3: j = s->model.addJoint(parent, pin::JointModelRZ(), M, name); break;
    case 4:
      j = s->model.addJoint(parent, pin::JointModelRevoluteUnaligned(axis[0], axis[1], axis[2]), M,
                            name);
      break;
    default: return -1;
  }
  Eigen::Matrix3d I;
  I << inertia[4], inertia[5], inertia[6], inertia[7], inertia[8], inertia[9], inertia[10],
      inertia[11], inertia[12];
  s->model.appendBodyToJoint(j, pin::Inertia(inertia[0], Eigen::Vector3d(inertia[1], inertia[2],
                                                                         inertia[3]), I));
  return int(j);
}

int ft_add_frame(void* h, const char* name, int parent_joint, const double* placement) {
  Tsid* s = static_cast<Tsid*>(h);
  return int(s->model.addFrame(pin::Frame(name, parent_joint, se3_from(placement), pin::OP_FRAME),
                               false));
}

// Armature (nv), then the data. Returns nv, or -1 if the model is too large.
int ft_finalize(void* h, const double* armature) {
  Tsid* s = static_cast<Tsid*>(h);
  int nv = s->model.nv;
  if (nv > FT_MAXV) return -1;
  for (int i = 0; i < nv; i++) s->model.armature[i] = armature[i];
  s->data = std::make_unique<pin::Data>(s->model);
  s->a0 = VectorXd::Zero(nv);
  return nv;
}

// Mass matrix (nv x nv, row-major) and nonlinear effects at (q, v), for tests.
void ft_terms(void* h, const double* q, const double* v, double* M, double* nle) {
  Tsid* s = static_cast<Tsid*>(h);
  int nq = s->model.nq, nv = s->model.nv;
  Eigen::Map<const VectorXd> Q(q, nq), V(v, nv);
  pin::crba(s->model, *s->data, Q, pin::Convention::WORLD);
  s->data->M.triangularView<Eigen::StrictlyLower>() = s->data->M.transpose().triangularView<Eigen::StrictlyLower>();
  pin::nonLinearEffects(s->model, *s->data, Q, V);
  for (int i = 0; i < nv; i++) {
    nle[i] = s->data->nle[i];
    for (int j = 0; j < nv; j++) M[i * nv + j] = s->data->M(i, j);
  }
}

int ft_configure(void* h, const FtParams* p, int n_worlds) {
  Tsid* s = static_cast<Tsid*>(h);
  if (p->nv != s->model.nv || p->nu > FT_MAXU || p->nr > FT_MAXV || p->n_toe > 2) return -1;
  s->p = *p;
  s->free_v.assign(p->v_of_r, p->v_of_r + p->nr);
  s->couplings.clear();
  for (int i = 0; i < p->nv; i++) {
    bool is_free = false;
    for (int k = 0; k < p->nr; k++) {
      is_free |= p->v_of_r[k] == i;
    }
    for (int k = 0; k < p->nr && !is_free; k++)
      if (p->G[i * p->nr + k] != 0.0) s->couplings.push_back({i, k, p->G[i * p->nr + k]});
  }
  for (int k = 0; k < p->nr; k++)  // the free rows of G must be the identity on free_v
    for (int j = 0; j < p->nr; j++)
      if (p->G[p->v_of_r[k] * p->nr + j] != (j == k ? 1.0 : 0.0)) return -2;
  s->M = MatrixXd::Zero(p->nv, p->nv);
  s->h = VectorXd::Zero(p->nv);
  s->Jt = MatrixXd::Zero(12, p->nv);
  s->Jtmp = MatrixXd::Zero(6, p->nv);
  s->Jbase = MatrixXd::Zero(6, p->nv);
  s->rt = VectorXd::Zero(12);
  s->wt = VectorXd::Zero(12);
  s->worlds.clear();
  s->worlds.resize(std::max(1, n_worlds));
  for (auto& w : s->worlds)
    for (int m = 0; m < 3; m++) init_mode(*s, w[m], m);
  s->configured = true;
  return 0;
}

// Section times [s] since the last call (zeros unless built with -DFT_PROFILE): rigid-body
// terms, QP assembly, QP solve, whole HL steps.
void ft_profile(double* out) {
#ifdef FT_PROFILE
  for (int i = 0; i < 4; i++) out[i] = ft_prof[i], ft_prof[i] = 0.0;
#else
  for (int i = 0; i < 4; i++) out[i] = 0.0;
#endif
}

// Forget the solvers (a reset: exact resume, as TaskSpaceID.reset).
void ft_reset(void* h, int world) {
  Tsid* s = static_cast<Tsid*>(h);
  for (int i = 0; i < int(s->worlds.size()); i++)
    if (world < 0 || world == i)
      for (auto& md : s->worlds[i]) md.qp.reset(), md.gi.reset();
}

// The QP solver of every solve from now on: 0 ProxQP (the default), 1 eiquadprog. The solvers
// are forgotten. Returns 0, or -1 for an unknown solver.
int ft_set_solver(void* h, int solver) {
  Tsid* s = static_cast<Tsid*>(h);
  if (solver != 0 && solver != 1) return -1;
  s->solver = solver;
  ft_reset(h, -1);
  return 0;
}

void ft_counters(void* h, long* out) {
  Tsid* s = static_cast<Tsid*>(h);
  out[0] = s->n_solves;
  out[1] = s->n_fallbacks;
  out[2] = s->n_resetups;
}

// Seconds spent inside ft_solve since the handle was made.
double ft_solve_seconds(void* h) { return static_cast<Tsid*>(h)->solve_seconds; }

static int solve_impl(Tsid* s, int world, const double* q, const double* v, int stance,
                      const FtTargets* tg, double* tau, FtResult* res);

// Torques (nu, actuator order) for the pinocchio state (q, v), stance 0 left / 1 right / 2 double.
int ft_solve(void* h, int world, const double* q, const double* v, int stance, const FtTargets* tg,
             double* tau, FtResult* res) {
  Tsid* s = static_cast<Tsid*>(h);
  if (world < 0 || world >= int(s->worlds.size())) return -1;
  double t0 = ft_now();
  int rc = solve_impl(s, world, q, v, stance, tg, tau, res);
  s->solve_seconds += ft_now() - t0;
  return rc;
}

static int solve_impl(Tsid* s, int world, const double* q, const double* v, int stance,
                      const FtTargets* tg, double* tau, FtResult* res) {
  if (!s->configured || stance < 0 || stance > 2) return -1;
  const FtParams& p = s->p;
  const pin::Model& model = s->model;
  pin::Data& data = *s->data;
  int nq = model.nq, nv = p.nv, nr = p.nr, nu = p.nu;
  res->saturated = res->fallback = res->fresh = 0;
  res->iterations = 0;
  s->n_solves++;
  if (!finite(q, nq) || !finite(v, nv)) {  // a diverged simulation: zero torque
    s->n_fallbacks++;
    res->fallback = 1;
    for (int a = 0; a < nu; a++) tau[a] = 0.0;
    return 0;
  }
  Mode& md = s->worlds[world][stance];
  Eigen::Map<const VectorXd> Q(q, nq), V(v, nv);
  FT_TIC(0);
  // rigid-body terms (as TaskSpaceID._measure)
  pin::computeJointJacobians(model, data, Q);
  pin::crba(model, data, Q, pin::Convention::WORLD);
  pin::nonLinearEffects(model, data, Q, V);
  pin::jacobianCenterOfMass(model, data, Q, false);
  pin::centerOfMass(model, data, Q, V, s->a0);  // forward kinematics with qdd = 0: Jdot v
  pin::updateFramePlacements(model, data);
  FT_TOC(0, 0);
  FT_TIC(1);
  MatrixXd& M = s->M;
  M = data.M;
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  MatrixXd Mr = reduce_rows(*s, reduce_cols(*s, M));  // G^T M G
  VectorXd hr = reduce_rows(*s, data.nle);
  // tasks other than posture
  MatrixXd& Jt = s->Jt;
  VectorXd &rt = s->rt, &wt = s->wt;
  MatrixXd& Jf = s->Jbase;  // preallocated: no heap allocation per tick
  Jf.setZero();
  pin::getFrameJacobian(model, data, p.base_frame, pin::LOCAL_WORLD_ALIGNED, Jf);
  pin::Motion ab = pin::getFrameClassicalAcceleration(model, data, p.base_frame, pin::LOCAL_WORLD_ALIGNED);
  const Eigen::Matrix3d Rb = data.oMf[p.base_frame].rotation();
  Eigen::Matrix3d Rd = pin::rpy::rpyToMatrix(tg->torso_rpy[0], tg->torso_rpy[1], tg->torso_rpy[2]);
  Jt.topRows(3) = Jf.bottomRows(3);
  rt.head(3) = p.kp_torso * pin::log3(Eigen::Matrix3d(Rd * Rb.transpose())) -
               p.kd_torso * (Jf.bottomRows(3) * V) - ab.angular();
  wt.head(3).setConstant(p.w_torso);
  Jt.row(3) = Jf.row(2);
  rt[3] = p.kp_height * (tg->base_height - data.oMf[p.base_frame].translation()[2]) +
          p.kd_height * (tg->base_height_rate - Jf.row(2).dot(V)) - ab.linear()[2];
  wt[3] = p.w_height;
  int n = 4;
  if (tg->has_com && p.w_com_xy > 0) {
    Jt.middleRows(n, 2) = data.Jcom.topRows(2);
    for (int k = 0; k < 2; k++)
      rt[n + k] = p.kp_com * (tg->com_xy[k] - data.com[0][k]) - p.kd_com * data.vcom[0][k] - data.acom[0][k];
    wt.segment(n, 2).setConstant(p.w_com_xy);
    n += 2;
  }
  if (stance != 2 && tg->has_swing) {
    int sw = p.foot_frame[stance == 0 ? 1 : 0];
    MatrixXd& Js = s->Jtmp;
    Js.setZero();
    pin::getFrameJacobian(model, data, sw, pin::LOCAL_WORLD_ALIGNED, Js);
    pin::Motion am = pin::getFrameClassicalAcceleration(model, data, sw, pin::LOCAL_WORLD_ALIGNED);
    Eigen::Matrix<double, 6, 1> asw;
    asw << am.linear(), am.angular();
    Eigen::Vector3d pos = data.oMf[sw].translation();
    const Eigen::Matrix3d rot = data.oMf[sw].rotation();
    Eigen::Matrix<double, 6, 1> vs = Js * V;
    if (tg->swing_xy_from_com) {
      Js.topRows(2) -= data.Jcom.topRows(2);
      for (int k = 0; k < 2; k++) {
        asw[k] -= data.acom[0][k];
        vs[k] -= data.vcom[0][k];
        pos[k] -= data.com[0][k];
      }
    }
    Jt.middleRows(n, 6) = Js;
    for (int k = 0; k < 3; k++)
      rt[n + k] = tg->swing_acc[k] + p.kp_swing * (tg->swing_pos[k] - pos[k]) +
                  p.kd_swing * (tg->swing_vel[k] - vs[k]) - asw[k];
    Eigen::Matrix3d Rsd = rot;
    if (tg->has_swing_rot)
      Rsd << tg->swing_rot[0], tg->swing_rot[1], tg->swing_rot[2], tg->swing_rot[3], tg->swing_rot[4],
          tg->swing_rot[5], tg->swing_rot[6], tg->swing_rot[7], tg->swing_rot[8];
    rt.segment(n + 3, 3) = p.kp_swing * pin::log3(Eigen::Matrix3d(Rsd * rot.transpose())) -
                           p.kd_swing * vs.tail(3) - asw.tail(3);
    wt.segment(n, 6).setConstant(p.w_swing);
    n += 6;
  }
  MatrixXd Jr = reduce_cols(*s, Jt.topRows(n));
  MatrixXd WJ = wt.head(n).asDiagonal() * Jr;
  int nx = md.nx, nw = 6 * md.nst;
  bool single = md.nst == 1;
  md.P.setZero();
  md.P.topLeftCorner(nr, nr).noalias() = Jr.transpose() * WJ;
  md.c.setZero();
  md.c.head(nr).noalias() = -(WJ.transpose() * rt.head(n));
  for (int r = 6; r < nr; r++) {  // joint posture (reduced coordinates 6: have identity Jacobians)
    double r_post = p.kp_posture * (p.posture_v[r] - q[p.q_of_r[r]]) - p.kd_posture * v[p.v_of_r[r]];
    md.P(r, r) += p.w_posture[r];
    md.c[r] -= p.w_posture[r] * r_post;
  }
  for (int r = 0; r < nr; r++) md.P(r, r) += p.w_reg;
  // stance contacts
  for (int i = 0; i < md.nst; i++) {
    int f = p.foot_frame[md.feet[i]];
    s->Jtmp.setZero();
    pin::getFrameJacobian(model, data, f, pin::LOCAL_WORLD_ALIGNED, s->Jtmp);
    md.Jc.middleRows(6 * i, 6) = s->Jtmp;
    pin::Motion af = pin::getFrameClassicalAcceleration(model, data, f, pin::LOCAL_WORLD_ALIGNED);
    md.acc_c.segment(6 * i, 3) = af.linear();
    md.acc_c.segment(6 * i + 3, 3) = af.angular();
  }
  MatrixXd Jcr = reduce_cols(*s, md.Jc);
  // torques tau = At x + bt (actuator order); the fallback uses the gravity term hr[act]
  VectorXd bt(nu), hact(nu);
  for (int a = 0; a < nu; a++) hact[a] = hr[p.act_r[a]];
  if (single) {
    // base dynamics Mr[:6] nudot + hr[:6] = Jcb^T w with Jcb = Jcr[:, :6] (invertible for a
    // sole): w = B nudot + w0. The QP in nudot is the same problem as the (nudot, w) one
    // without the wrench's near-flat directions (ProxQP needed up to ~1800 iterations there)
    Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(Eigen::Matrix<double, 6, 6>(Jcr.leftCols(6).transpose()));
    md.B = lu.solve(Mr.topRows(6));
    md.w0 = lu.solve(hr.head(6));
    md.P.noalias() += p.w_reg_wrench * (md.B.transpose() * md.B);
    md.c.noalias() += p.w_reg_wrench * (md.B.transpose() * md.w0);
    md.A = Jcr;
    md.b = -md.acc_c;
    for (int a = 0; a < nu; a++) {
      int r = p.act_r[a];
      md.At.row(a) = Mr.row(r) - Jcr.col(r).transpose() * md.B;
      bt[a] = hr[r] - Jcr.col(r).dot(md.w0);
    }
  } else {
    for (int i = nr; i < nx; i++) md.P(i, i) += p.w_reg_wrench;
    md.A.topLeftCorner(6, nr) = Mr.topRows(6);
    md.A.topRightCorner(6, nw) = -Jcr.leftCols(6).transpose();
    md.A.bottomLeftCorner(nw, nr) = Jcr;
    md.b.head(6) = -hr.head(6);
    md.b.tail(nw) = -md.acc_c;
    for (int a = 0; a < nu; a++) {
      int r = p.act_r[a];
      md.At.row(a).head(nr) = Mr.row(r);
      md.At.row(a).tail(nw) = -Jcr.col(r).transpose();
      bt[a] = hr[r];
    }
  }
  md.C.topRows(nu) = md.At;
  for (int a = 0; a < nu; a++) {
    md.l[a] = -p.limit[a] - bt[a];
    md.u[a] = p.limit[a] - bt[a];
  }
  int k = nu;
  for (int t = 0; t < p.n_toe; t++) {  // motor torques T (tau_p, tau_r) within the motor limit
    int ip = p.toe_pairs[2 * t], ir = p.toe_pairs[2 * t + 1];
    for (int r = 0; r < 2; r++) {
      md.C.row(k + r) = p.toe_T[2 * r] * md.At.row(ip) + p.toe_T[2 * r + 1] * md.At.row(ir);
      double tb = p.toe_T[2 * r] * bt[ip] + p.toe_T[2 * r + 1] * bt[ir];
      md.l[k + r] = -p.toe_motor_limit - tb;
      md.u[k + r] = p.toe_motor_limit - tb;
    }
    k += 2;
  }
  for (int i = 0; i < md.nst; i++) {  // local wrench = blockdiag(R^T, R^T) w
    const Eigen::Matrix3d R = data.oMf[p.foot_frame[md.feet[i]]].rotation();
    Eigen::Matrix<double, 11, 6> Cw;
    Cw.leftCols(3) = md.cone.leftCols(3) * R.transpose();
    Cw.rightCols(3) = md.cone.rightCols(3) * R.transpose();
    md.u.segment(k, 11).setZero();
    md.u[k] = -p.f_min;
    if (single) {
      md.C.middleRows(k, 11).noalias() = Cw * md.B;
      md.u.segment(k, 11).noalias() -= Cw * md.w0;
    } else {
      md.C.block(k, nr + 6 * i, 11, 6) = Cw;
    }
    k += 11;
  }
  FT_TOC(1, 1);
  FT_TIC(2);
  // solve; an updated ProxQP solver that fails gets one fresh setup on the same QP before the
  // fallback (eiquadprog keeps no state between ticks: its failure is final)
  bool ok = false, fresh = false;
  for (int attempt = 0; attempt < 2; attempt++) {
    int iters = 0;
    ok = qp_solve(*s, md, fresh, iters);
    res->iterations += iters;
    if (ok) break;
    md.qp.reset();
    if (fresh || s->solver == 1) break;
    s->n_resetups++;
  }
  FT_TOC(2, 2);
  res->fresh = fresh;
  for (int i = 0; i < 12; i++) res->wrench[i] = 0.0;
  if (ok) {
    const VectorXd& x = md.x;
    VectorXd t = md.At * x + bt;
    for (int a = 0; a < nu; a++) tau[a] = t[a];
    if (single) {
      VectorXd w = md.B * x + md.w0;
      for (int j = 0; j < 6; j++) res->wrench[6 * md.feet[0] + j] = w[j];
    } else {
      for (int i = 0; i < md.nst; i++)
        for (int j = 0; j < 6; j++) res->wrench[6 * md.feet[i] + j] = x[nr + 6 * i + j];
    }
  } else {  // gravity-compensating joint PD toward the posture
    s->n_fallbacks++;
    res->fallback = 1;
    for (int a = 0; a < nu; a++) {
      int r = p.act_r[a];
      double t = hact[a] + p.kp_posture * (p.posture_v[r] - q[p.q_of_r[r]]) - p.kd_posture * v[p.v_of_r[r]];
      tau[a] = std::isfinite(t) ? t : 0.0;
    }
  }
  for (int a = 0; a < nu; a++) {
    double lim = p.limit[a];
    tau[a] = tau[a] > lim ? lim : (tau[a] < -lim ? -lim : tau[a]);
    if (std::fabs(tau[a]) >= lim * (1 - 1e-6)) res->saturated = 1;
  }
  return 0;
}

// ------------------------------------------------------------------ the 3D gait (Gait3D)
static void gait_swing_xy(const FtGait* g, const FtGaitParams* P, double* sx, double* sy) {
  double s = (g->t < P->T ? g->t : P->T) - g->t_plan;
  eval_poly(g->cx, s, sx, sx + 1, sx + 2);
  eval_poly(g->cy, s, sy, sy + 1, sy + 2);
}

static void gait_start_step(FtGait* g, const FtGaitParams* P, int stance, const double* p_rel,
                            const double* v_rel, double z_sw) {
  g->stance = stance;
  g->t = g->t_plan = 0.0;
  g->z0 = z_sw;
  quintic(p_rel[0], v_rel[0], 0.0, g->command[0], P->T, g->v_land[0], g->cx);
  quintic(p_rel[1], v_rel[1], 0.0, g->command[1], P->T, g->v_land[1], g->cy);
}

// references of this tick (pitch (3), base height above the contact (3), swing pos/vel/acc
// (x, y relative to the CoM, z world)), then time advances by dt
static void gait_advance(FtGait* g, const FtGaitParams* P, double com_x, double* pitch, double* hgt,
                         double* pos, double* vel, double* acc) {
  double dh[3], sx[3], sy[3], T = P->T;
  filt_step(&g->f_pitch[0], &g->f_pitch[1], P->w_filt, g->command[2], P->dt, pitch);
  filt_step(&g->f_dh[0], &g->f_dh[1], P->w_filt, g->command[3], P->dt, dh);
  gait_swing_xy(g, P, sx, sy);
  if (g->t >= T) sx[1] = sx[2] = sy[1] = sy[2] = 0.0;
  double zT = (com_x + g->command[0]) * g->tan_alpha - P->z_off;
  double tau = g->t / T;
  if (tau <= 1.0) {
    double bz[5];
    swing_z_bezier(tau, g->z0, zT, P->clearance, bz);
    pos[2] = bz[0];
    vel[2] = bz[1] / T;
    acc[2] = bz[2] / (T * T);
  } else {
    pos[2] = zT - P->v_late * (g->t - T);
    vel[2] = -P->v_late;
    acc[2] = 0.0;
  }
  pos[0] = sx[0], vel[0] = sx[1], acc[0] = sx[2];
  pos[1] = sy[0], vel[1] = sy[1], acc[1] = sy[2];
  hgt[0] = P->H_nom + dh[0], hgt[1] = dh[1], hgt[2] = dh[2];
  g->t += P->dt;
}

// ------------------------------------------------------------------ the world (SpatialWorld)
static double foot_force(const mjModel* m, const mjData* d, const FtGaitParams* P, int side) {
  double total = 0.0, f6[6];
  int fg = P->foot_geom[side], fl = P->floor_geom;
  for (int i = 0; i < d->ncon; i++) {
    int a = d->contact[i].geom[0], b = d->contact[i].geom[1];
    if ((a == fg || b == fg) && (a == fl || b == fl)) {
      mj_contactForce(m, d, i, f6);
      total += f6[0];
    }
  }
  return total;
}

static int non_foot_contact(const mjData* d, const FtGaitParams* P) {
  for (int i = 0; i < d->ncon; i++) {
    int a = d->contact[i].geom[0], b = d->contact[i].geom[1];
    int other = a == P->floor_geom ? b : (b == P->floor_geom ? a : -1);
    if (other >= 0 && other != P->foot_geom[0] && other != P->foot_geom[1]) return 1;
  }
  return 0;
}

// sole of `leg` minus the CoM (x, y), its rate, and the sole's height (SpatialCore._swing_state)
static void swing_state(const mjModel* m, mjData* d, const FtGaitParams* P, int leg, double* p_rel,
                        double* v_rel, double* z) {
  double jp[3 * FT_MAXV];
  int nv = m->nv, site = P->sole_site[leg];
  mj_jacSite(m, d, jp, NULL, site);
  mj_subtreeVel(m, d);
  const mjtNum* p = d->site_xpos + 3 * site;
  const mjtNum* com = d->subtree_com + 3 * P->torso_body;
  const mjtNum* vc = d->subtree_linvel + 3 * P->torso_body;
  for (int r = 0; r < 2; r++) {
    double s = 0.0;
    for (int j = 0; j < nv; j++) s += jp[r * nv + j] * d->qvel[j];
    p_rel[r] = p[r] - com[r];
    v_rel[r] = s - vc[r];
  }
  *z = p[2];
}

// (q, v) in pinocchio's convention from MuJoCo's qpos, qvel (PinTwin.state_from_mujoco)
static void state_from_mujoco(const mjModel* m, const mjData* d, double* q, double* v) {
  for (int i = 0; i < m->nq; i++) q[i] = d->qpos[i];
  for (int i = 0; i < m->nv; i++) v[i] = d->qvel[i];
  q[3] = d->qpos[4], q[4] = d->qpos[5], q[5] = d->qpos[6], q[6] = d->qpos[3];
  double R[9];
  mju_quat2Mat(R, d->qpos + 3);
  for (int r = 0; r < 3; r++) v[r] = R[r] * d->qvel[0] + R[3 + r] * d->qvel[1] + R[6 + r] * d->qvel[2];
}

// torques reaching the motors: u of g->delay ticks ago (zero until then), CoreWorlds._delayed
static void delayed(FtGait* g, int nu, double* u) {
  if (!g->delay) return;
  double* slot = g->queue + ((g->q_head + g->q_len) % FT_MAXDELAY) * FT_MAXU;
  std::memcpy(slot, u, sizeof(double) * nu);
  g->q_len++;
  if (g->q_len > g->delay) {
    std::memcpy(u, g->queue + g->q_head * FT_MAXU, sizeof(double) * nu);
    g->q_head = (g->q_head + 1) % FT_MAXDELAY;
    g->q_len--;
  } else {
    for (int a = 0; a < nu; a++) u[a] = 0.0;
  }
}

// One HL step of one world: n_ticks of (touchdown check, gait references, TSID, delay, push,
// mj_step), the command already set on g (Gait3D.set_command). Returns 0, or -1 on bad sizes.
int ft_hl_step(void* h, int world, const mjModel* m, mjData* d, const FtGaitParams* P, FtGait* g,
               int n_ticks, FtOut* out) {
  Tsid* s = static_cast<Tsid*>(h);
  const FtParams& p = s->p;
  if (!s->configured || m->nv != p.nv || P->nu != p.nu || m->nu != p.nu || g->delay > FT_MAXDELAY - 1 ||
      world < 0 || world >= int(s->worlds.size()))
    return -1;
  double q[FT_MAXV + 1], v[FT_MAXV], tau[FT_MAXU];
  FtTargets tg;
  std::memset(&tg, 0, sizeof(tg));
  tg.has_swing = tg.swing_xy_from_com = tg.has_swing_rot = 1;
  std::memcpy(tg.swing_rot, g->swing_rot, sizeof(tg.swing_rot));
  FtResult res;
  long before[3] = {s->n_solves, s->n_fallbacks, s->n_resetups};
  std::memset(out, 0, sizeof(FtOut));
  mjtNum* xfrc = d->xfrc_applied + 6 * P->torso_body;
  FT_TIC(3);
  for (int k = 0; k < n_ticks; k++) {
    if (g->t / P->T >= P->td_min && foot_force(m, d, P, 1 - g->stance) > 0.0) {  // touchdown
      double p_rel[2], v_rel[2], z;
      swing_state(m, d, P, g->stance, p_rel, v_rel, &z);  // the old stance foot lifts off
      g->n_steps++;
      gait_start_step(g, P, 1 - g->stance, p_rel, v_rel, z);
      out->touchdowns++;
    }
    const mjtNum* pc = d->site_xpos + 3 * P->sole_site[g->stance];
    double pitch[3], hgt[3];
    gait_advance(g, P, d->subtree_com[3 * P->torso_body], pitch, hgt, tg.swing_pos, tg.swing_vel, tg.swing_acc);
    tg.torso_rpy[1] = pitch[0];
    tg.base_height = pc[2] + hgt[0];
    tg.base_height_rate = hgt[1];
    if (P->height_follows_slope) {  // above the ground under the base (GaitConfig.height_follows_slope)
      tg.base_height += g->tan_alpha * (d->qpos[0] - pc[0]);
      tg.base_height_rate += g->tan_alpha * d->qvel[0];
    }
    state_from_mujoco(m, d, q, v);
    ft_solve(h, world, q, v, g->stance, &tg, tau, &res);
    out->saturated += res.saturated;
    out->last_fallback = res.fallback;
    if (!res.fallback) std::memcpy(out->last_wrench, res.wrench, sizeof(res.wrench));
    delayed(g, p.nu, tau);
    bool pushing = g->push_t0 <= d->time && d->time < g->push_t1;
    for (int i = 0; i < 3; i++) xfrc[i] = pushing ? g->push_force[i] : 0.0;
    for (int a = 0; a < p.nu; a++) d->ctrl[a] = tau[a];
    mj_step(m, d);
    out->non_foot += non_foot_contact(d, P);
  }
  FT_TOC(3, 3);
  out->solves = int(s->n_solves - before[0]);
  out->fallbacks = int(s->n_fallbacks - before[1]);
  out->resetups = int(s->n_resetups - before[2]);
  return 0;
}

}  // extern "C"
