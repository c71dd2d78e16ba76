// Fast low level: one HL step of a planar biped (gait references + task-space feedback
// linearization + MuJoCo stepping) for one world, in C.
//
// This is a line-by-line port of the reference Python path (tsl_rl/gait.py,
// tsl_rl/control/outputs.py, tsl_rl/control/fl.py and TaskSpaceEnv._hl_step in
// envs/task_space.py); tests/test_fast_ll.py checks both give the same torques and rollouts.
// It is called through ctypes (tsl_rl/control/fast.py) with the addresses of the mjModel and
// mjData that the Python bindings own. Keep the two in step when either changes.

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "_gait_poly.h"

#define TSL_MAXV 32            // max dofs
#define TSL_MAXU 16            // max actuators
#define TSL_MAXY 6             // max task-space outputs
#define TSL_MAXN (TSL_MAXV + TSL_MAXU + 2)

typedef struct {
  int base_site, torso_body, root_body;
  int foot_body[2], foot_site[2], foot_geom[2], floor_geom;
  int flat_feet, n_out, nu, height_follows_slope;  // the last: GaitConfig.height_follows_slope
  int act_dof[TSL_MAXU];
  double foot_radius[2];
  double torque_limit[TSL_MAXU];
  double kp[TSL_MAXY], kd[TSL_MAXY];
  // gait configuration (tsl_rl.gait.GaitConfig)
  double T, clearance, H_nom, z_off, td_min, freeze, v_late, w_filt, dt, mass;
} TslParams;

typedef struct {
  double t, t_plan, z0, v_land, alpha, tan_alpha;
  double cx[6];
  double command[4];
  double fx[3], fv[3];          // reference filters: pitch, height offset, swing x target
  double normal[3];
  double stance_start[3];
  double slip_max, L_td;
  double push_force[3], push_t0, push_t1;
  int stance, n_steps, n_scuffs, pad;
} TslGait;

typedef struct {
  int saturated, non_foot, touchdowns, ticks;
} TslOut;

// ------------------------------------------------------------------ trajectories
static void swing_x(const TslGait* g, const TslParams* P, double* out) {
  double t = g->t < P->T ? g->t : P->T;
  eval_poly(g->cx, t - g->t_plan, out, out + 1, out + 2);
}

static void gait_start_step(TslGait* g, const TslParams* P, int stance, const double* p_sw,
                            const double* v_sw) {
  g->stance = stance;
  g->t = 0.0;
  g->z0 = p_sw[1];
  g->t_plan = 0.0;
  quintic(p_sw[0], v_sw[0], 0.0, g->command[0], P->T, g->v_land, g->cx);
}

static void gait_set_command(TslGait* g, const TslParams* P, const double* cmd, double base_vel) {
  for (int i = 0; i < 4; i++) g->command[i] = cmd[i];
  g->v_land = -base_vel;
  if (g->t / P->T < P->freeze) {
    double s[3];
    swing_x(g, P, s);
    g->t_plan = g->t;
    quintic(s[0], s[1], s[2], g->command[0], P->T - g->t, g->v_land, g->cx);
  }
}

static void gait_advance(TslGait* g, const TslParams* P, double* y, double* yd, double* ydd) {
  double pitch[3], dh[3], px[3], sx[3], sz[3];
  double dt = P->dt, T = P->T;
  filt_step(&g->fx[0], &g->fv[0], P->w_filt, g->command[2], dt, pitch);
  filt_step(&g->fx[1], &g->fv[1], P->w_filt, g->command[3], dt, dh);
  filt_step(&g->fx[2], &g->fv[2], P->w_filt, g->command[0], dt, px);
  swing_x(g, P, sx);
  if (g->t >= T) {
    sx[1] = 0.0;
    sx[2] = 0.0;
  }
  double zT = -(P->H_nom + dh[0]) + px[0] * g->tan_alpha - P->z_off;
  double zT_v = -dh[1] + px[1] * g->tan_alpha;
  double zT_a = -dh[2] + px[2] * g->tan_alpha;
  double tau = g->t / T;
  if (tau <= 1.0) {
    double bz[5];
    swing_z_bezier(tau, g->z0, zT, P->clearance, bz);
    sz[0] = bz[0];
    sz[1] = bz[1] / T + bz[3] * zT_v;
    sz[2] = bz[2] / (T * T) + 2.0 * bz[4] / T * zT_v + bz[3] * zT_a;
  } else {
    sz[0] = zT - P->v_late * (g->t - T);
    sz[1] = zT_v - P->v_late;
    sz[2] = zT_a;
  }
  y[0] = pitch[0]; yd[0] = pitch[1]; ydd[0] = pitch[2];
  y[1] = P->H_nom + dh[0]; yd[1] = dh[1]; ydd[1] = dh[2];
  y[2] = sx[0]; yd[2] = sx[1]; ydd[2] = sx[2];
  y[3] = sz[0]; yd[3] = sz[1]; ydd[3] = sz[2];
  if (P->flat_feet) {
    y[4] = -g->alpha; y[5] = -g->alpha;
    yd[4] = yd[5] = ydd[4] = ydd[5] = 0.0;
  }
  g->t += dt;
}

// ------------------------------------------------------------------ kinematics
static double body_pitch(const mjData* d, int body) {
  const mjtNum* R = d->xmat + 9 * body;
  return atan2(R[2], R[8]);
}

static void contact_point(const mjData* d, const TslParams* P, const TslGait* g, int leg, double* out) {
  const mjtNum* s = d->site_xpos + 3 * P->foot_site[leg];
  for (int i = 0; i < 3; i++) out[i] = s[i] - P->foot_radius[leg] * g->normal[i];
}

static double dot(const double* a, const double* b, int n) {
  double s = 0.0;
  for (int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

// point velocity (world) of a world point attached to body
static void point_vel(const mjModel* m, const mjData* d, const double* p, int body, double* v) {
  double jacp[3 * TSL_MAXV];
  mj_jac(m, d, jacp, NULL, p, body);
  for (int r = 0; r < 3; r++) v[r] = dot(jacp + r * m->nv, d->qvel, m->nv);
}

static void rel_foot(const mjModel* m, const mjData* d, const TslParams* P, const TslGait* g, int leg,
                     double* p2, double* v2) {
  double pc[3], vc[3], vb[3];
  const mjtNum* pb = d->site_xpos + 3 * P->base_site;
  contact_point(d, P, g, leg, pc);
  point_vel(m, d, pc, P->foot_body[leg], vc);
  point_vel(m, d, pb, P->torso_body, vb);
  p2[0] = pc[0] - pb[0];
  p2[1] = pc[2] - pb[2];
  v2[0] = vc[0] - vb[0];
  v2[1] = vc[2] - vb[2];
}

static int foot_in_contact(const mjData* d, int geom) {
  for (int i = 0; i < d->ncon; i++)
    if (d->contact[i].geom[0] == geom || d->contact[i].geom[1] == geom) return 1;
  return 0;
}

static int non_foot_contact(const mjData* d, const TslParams* P) {
  for (int i = 0; i < d->ncon; i++) {
    int a = d->contact[i].geom[0], b = d->contact[i].geom[1];
    int other = (a == P->floor_geom) ? b : a;
    if (other != P->foot_geom[0] && other != P->foot_geom[1]) return 1;
  }
  return 0;
}

// angular momentum y about point p (subtree quantities of the root body)
static double angmom_y(const mjModel* m, mjData* d, const TslParams* P, const double* p) {
  mj_subtreeVel(m, d);
  int b = P->root_body;
  const mjtNum* c = d->subtree_com + 3 * b;
  const mjtNum* v = d->subtree_linvel + 3 * b;
  double r[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
  return d->subtree_angmom[3 * b + 1] + P->mass * (r[2] * v[0] - r[0] * v[2]);
}

// ------------------------------------------------------------------ FL
// Gaussian elimination with partial pivoting: solves A x = b in place (A n x n row-major).
static int solve(double* A, double* b, int n) {
  for (int k = 0; k < n; k++) {
    int piv = k;
    double best = fabs(A[k * n + k]);
    for (int i = k + 1; i < n; i++)
      if (fabs(A[i * n + k]) > best) { best = fabs(A[i * n + k]); piv = i; }
    if (best == 0.0) return -1;
    if (piv != k) {
      for (int j = 0; j < n; j++) { double t = A[k * n + j]; A[k * n + j] = A[piv * n + j]; A[piv * n + j] = t; }
      double t = b[k]; b[k] = b[piv]; b[piv] = t;
    }
    double inv = 1.0 / A[k * n + k];
    for (int i = k + 1; i < n; i++) {
      double f = A[i * n + k] * inv;
      if (f == 0.0) continue;
      for (int j = k; j < n; j++) A[i * n + j] -= f * A[k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < n; j++) s -= A[k * n + j] * b[j];
    b[k] = s / A[k * n + k];
  }
  return 0;
}

// torques u (nu) for the current state and references; returns 1 if any was clipped
int tsl_fl_torque(const mjModel* m, const mjData* d, const TslParams* P, const TslGait* g,
                  const double* y_d, const double* yd_d, const double* ydd_d, double* u, double* raw) {
  int nv = m->nv, nu = P->nu, ny = P->n_out, n = nv + nu + 2;
  int st = g->stance, sw = 1 - st;
  double jp[3][3 * TSL_MAXV], jr[3][3 * TSL_MAXV], jpd[3][3 * TSL_MAXV], jrd[3][3 * TSL_MAXV];
  double pts[3][3];
  const mjtNum* pb = d->site_xpos + 3 * P->base_site;
  for (int i = 0; i < 3; i++) pts[0][i] = pb[i];
  contact_point(d, P, g, st, pts[1]);
  contact_point(d, P, g, sw, pts[2]);
  int bodies[3] = {P->torso_body, P->foot_body[st], P->foot_body[sw]};
  for (int k = 0; k < 3; k++) {
    mj_jac(m, d, jp[k], jr[k], pts[k], bodies[k]);
    mj_jacDot(m, d, jpd[k], jrd[k], pts[k], bodies[k]);
  }
  double J[TSL_MAXY][TSL_MAXV], Jd[TSL_MAXY][TSL_MAXV], y[TSL_MAXY];
  for (int j = 0; j < nv; j++) {
    J[0][j] = jr[0][nv + j];                       Jd[0][j] = jrd[0][nv + j];
    J[1][j] = jp[0][2 * nv + j] - jp[1][2 * nv + j]; Jd[1][j] = jpd[0][2 * nv + j] - jpd[1][2 * nv + j];
    J[2][j] = jp[2][j] - jp[0][j];                 Jd[2][j] = jpd[2][j] - jpd[0][j];
    J[3][j] = jp[2][2 * nv + j] - jp[0][2 * nv + j]; Jd[3][j] = jpd[2][2 * nv + j] - jpd[0][2 * nv + j];
    if (P->flat_feet) {
      J[4][j] = jr[2][nv + j]; Jd[4][j] = jrd[2][nv + j];
      J[5][j] = jr[1][nv + j]; Jd[5][j] = jrd[1][nv + j];
    }
  }
  y[0] = body_pitch(d, P->torso_body);
  y[1] = pb[2] - pts[1][2];
  y[2] = pts[2][0] - pb[0];
  y[3] = pts[2][2] - pb[2];
  if (P->flat_feet) {
    y[4] = body_pitch(d, P->foot_body[sw]);
    y[5] = body_pitch(d, P->foot_body[st]);
  }
  static double A[TSL_MAXN * TSL_MAXN];  // not thread-safe: one HL step at a time per process
  double b[TSL_MAXN], M[TSL_MAXV * TSL_MAXV];
  memset(A, 0, sizeof(double) * n * n);
  mj_fullM(m, d, M);
  for (int i = 0; i < nv; i++) {
    for (int j = 0; j < nv; j++) A[i * n + j] = M[i * nv + j];
    A[i * n + nv + nu] = -jp[1][i];               // -Jc^T, x row of the stance point
    A[i * n + nv + nu + 1] = -jp[1][2 * nv + i];  // z row
    b[i] = d->qfrc_passive[i] - d->qfrc_bias[i];
  }
  for (int a = 0; a < nu; a++) A[P->act_dof[a] * n + nv + a] = -1.0;
  for (int j = 0; j < nv; j++) {
    A[nv * n + j] = jp[1][j];
    A[(nv + 1) * n + j] = jp[1][2 * nv + j];
  }
  b[nv] = -dot(jpd[1], d->qvel, nv);
  b[nv + 1] = -dot(jpd[1] + 2 * nv, d->qvel, nv);
  for (int r = 0; r < ny; r++) {
    for (int j = 0; j < nv; j++) A[(nv + 2 + r) * n + j] = J[r][j];
    double ydot = dot(J[r], d->qvel, nv);
    double a_star = ydd_d[r] + P->kd[r] * (yd_d[r] - ydot) + P->kp[r] * (y_d[r] - y[r]);
    b[nv + 2 + r] = a_star - dot(Jd[r], d->qvel, nv);
  }
  if (solve(A, b, n) != 0) {
    for (int a = 0; a < nu; a++) u[a] = raw[a] = 0.0;
    return 1;
  }
  int sat = 0;
  for (int a = 0; a < nu; a++) {
    double v = b[nv + a], lim = P->torque_limit[a];
    raw[a] = v;
    if (fabs(v) > lim) sat = 1;
    u[a] = v > lim ? lim : (v < -lim ? -lim : v);
  }
  return sat;
}

// ------------------------------------------------------------------ HL step
static void touchdown(const mjModel* m, mjData* d, const TslParams* P, TslGait* g) {
  int old = g->stance;
  double pc[3], p2[2], v2[2];
  contact_point(d, P, g, old, pc);
  double dx = pc[0] - g->stance_start[0], dz = pc[2] - g->stance_start[2];
  double slip = sqrt(dx * dx + dz * dz);
  if (slip > g->slip_max) g->slip_max = slip;
  rel_foot(m, d, P, g, old, p2, v2);
  g->n_steps += 1;
  gait_start_step(g, P, 1 - old, p2, v2);
  contact_point(d, P, g, g->stance, pc);
  for (int i = 0; i < 3; i++) g->stance_start[i] = pc[i];
  g->L_td = angmom_y(m, d, P, pc);
}

// One HL step: new command, then n_ticks of (touchdown check, references, FL, physics).
// The data must be in the post-mj_step1 state; it is left in that state.
int tsl_hl_step(const mjModel* m, mjData* d, const TslParams* P, TslGait* g, const double* command,
                int n_ticks, TslOut* out) {
  double vb[3], y[TSL_MAXY], yd[TSL_MAXY], ydd[TSL_MAXY], u[TSL_MAXU], raw[TSL_MAXU];
  if (m->nv > TSL_MAXV || P->nu > TSL_MAXU) return -1;
  point_vel(m, d, d->site_xpos + 3 * P->base_site, P->torso_body, vb);
  gait_set_command(g, P, command, vb[0]);
  out->saturated = out->non_foot = out->touchdowns = 0;
  mjtNum* xfrc = d->xfrc_applied + 6 * P->torso_body;
  for (int k = 0; k < n_ticks; k++) {
    if (foot_in_contact(d, P->foot_geom[1 - g->stance])) {
      if (g->t / P->T >= P->td_min) {
        touchdown(m, d, P, g);
        out->touchdowns++;
      } else {
        g->n_scuffs++;
      }
    }
    gait_advance(g, P, y, yd, ydd);
    if (P->height_follows_slope && g->tan_alpha != 0.0) {  // above the ground under the base (GaitConfig)
      const mjtNum* pb = d->site_xpos + 3 * P->base_site;
      double pc[3], vb[3];
      contact_point(d, P, g, g->stance, pc);
      point_vel(m, d, pb, P->torso_body, vb);
      y[1] += g->tan_alpha * (pb[0] - pc[0]);
      yd[1] += g->tan_alpha * vb[0];
    }
    out->saturated += tsl_fl_torque(m, d, P, g, y, yd, ydd, u, raw);
    for (int a = 0; a < P->nu; a++) d->ctrl[a] = u[a];
    int pushing = (g->push_t0 <= d->time && d->time < g->push_t1);
    for (int i = 0; i < 3; i++) xfrc[i] = pushing ? g->push_force[i] : 0.0;
    mj_step2(m, d);
    mj_step1(m, d);
    out->non_foot += non_foot_contact(d, P);
  }
  out->ticks = n_ticks;
  return 0;
}

// State readout after an HL step (see World.readout): out[15] =
// base position (3), stance contact point (3), L^y about it, centroidal L (3), CoM (3),
// torso pitch, 1 if qpos and qvel are finite else 0.
void tsl_readout(const mjModel* m, mjData* d, const TslParams* P, const TslGait* g, double* out) {
  const mjtNum* pb = d->site_xpos + 3 * P->base_site;
  double pc[3];
  contact_point(d, P, g, g->stance, pc);
  mj_subtreeVel(m, d);
  int b = P->root_body;
  const mjtNum* c = d->subtree_com + 3 * b;
  const mjtNum* v = d->subtree_linvel + 3 * b;
  const mjtNum* Lc = d->subtree_angmom + 3 * b;
  double r[3] = {c[0] - pc[0], c[1] - pc[1], c[2] - pc[2]};
  for (int i = 0; i < 3; i++) {
    out[i] = pb[i];
    out[3 + i] = pc[i];
    out[7 + i] = Lc[i];
    out[10 + i] = c[i];
  }
  out[6] = Lc[1] + P->mass * (r[2] * v[0] - r[0] * v[2]);
  out[13] = body_pitch(d, P->torso_body);
  int finite = 1;
  for (int i = 0; i < m->nq; i++) finite &= isfinite(d->qpos[i]);
  for (int i = 0; i < m->nv; i++) finite &= isfinite(d->qvel[i]);
  out[14] = finite;
}
