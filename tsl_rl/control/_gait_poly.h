// Trajectory pieces shared by the compiled low levels (_fastll.c, planar; _fasttsid.cpp, Digit):
// C ports of tsl_rl/gait.py's quintic, eval_poly, swing_z_bezier and _Filter2.step.
#ifndef TSL_GAIT_POLY_H
#define TSL_GAIT_POLY_H

// Coefficients c0..c5 of the quintic from (p0, v0, a0) to (p1, v1, 0) over duration d.
static void quintic(double p0, double v0, double a0, double p1, double d, double v1, double* c) {
  double d2 = d * d, d3 = d2 * d, d4 = d3 * d, d5 = d4 * d;
  c[0] = p0;
  c[1] = v0;
  c[2] = a0 / 2.0;
  c[3] = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * d - (3 * a0) * d2) / (2 * d3);
  c[4] = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * d + (3 * a0) * d2) / (2 * d4);
  c[5] = (12 * (p1 - p0) - (6 * v1 + 6 * v0) * d - a0 * d2) / (2 * d5);
}

static void eval_poly(const double* c, double s, double* p, double* v, double* a) {
  *p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
  *v = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])));
  *a = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]));
}

// Critically damped filter x'' = w^2 (u - x) - 2 w x', semi-implicit Euler; out = (x, v, a)
// before the update.
static void filt_step(double* x, double* v, double w, double u, double dt, double* out) {
  double a = w * w * (u - *x) - 2.0 * w * (*v);
  out[0] = *x;
  out[1] = *v;
  out[2] = a;
  *v += dt * a;
  *x += dt * (*v);
}

// Bezier [z0, z0, m, m, zT, zT] at tau in [0, 1]: out = (z, dz/dtau, d2z/dtau2, dz/dzT,
// d(dz/dtau)/dzT).
static void swing_z_bezier(double tau, double z0, double zT, double clearance, double* out) {
  double m = 0.5 * (z0 + zT) + 1.6 * clearance, u = 1.0 - tau;
  double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  double b2 = 10 * t2 * u3, b3 = 10 * t3 * u2, b45 = 5 * t4 * u + t5;
  double s0 = m - z0, s1 = z0 - m, s2 = zT - m, s3 = m - zT;
  out[0] = z0 * (u5 + 5 * tau * u4) + m * (b2 + b3) + zT * b45;
  out[1] = 20 * tau * u3 * (m - z0) + 20 * t3 * u * (zT - m);
  out[2] = 20 * (s0 * u3 + 3 * s1 * tau * u2 + 3 * s2 * t2 * u + s3 * t3);
  out[3] = 0.5 * (b2 + b3) + b45;
  out[4] = 10 * tau * u3 + 10 * t3 * u;
}

#endif
