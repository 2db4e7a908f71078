/* ik.c -- damped least squares on the generated forward kinematics (see ik.h). */
#include "ik.h"

#include <math.h>
#include <string.h>

int fk_x(const double q[NJ], double x[6]) {
  const casadi_real *arg[HIC(forward_kinematics_SZ_ARG) + 1];
  casadi_real *res[HIC(forward_kinematics_SZ_RES) + 1];
  casadi_int iw[HIC(forward_kinematics_SZ_IW) + 1];
  casadi_real w[HIC(forward_kinematics_SZ_W) + 1];
  double b_p_E[3];
  arg[0] = q;
  res[0] = x;
  res[1] = b_p_E;
  return HIC(forward_kinematics)(arg, res, iw, w, 0) != 0 ? -1 : 0;
}

static double wrap(double a) { return atan2(sin(a), cos(a)); }

/* Solve A y = b for a symmetric positive definite 6 x 6 A (Cholesky, in place). */
static int spd_solve6(double A[6][6], double b[6]) {
  int i, j, k;
  for (j = 0; j < 6; ++j) {
    double d = A[j][j];
    for (k = 0; k < j; ++k) d -= A[j][k] * A[j][k];
    if (!(d > 0.0)) return -1;
    A[j][j] = sqrt(d);
    for (i = j + 1; i < 6; ++i) {
      double v = A[i][j];
      for (k = 0; k < j; ++k) v -= A[i][k] * A[j][k];
      A[i][j] = v / A[j][j];
    }
  }
  for (i = 0; i < 6; ++i) {
    for (k = 0; k < i; ++k) b[i] -= A[i][k] * b[k];
    b[i] /= A[i][i];
  }
  for (i = 5; i >= 0; --i) {
    for (k = i + 1; k < 6; ++k) b[i] -= A[k][i] * b[k];
    b[i] /= A[i][i];
  }
  return 0;
}

int ik_solve(const double x_target[6], const double q_near[NJ], const double q_min[NJ], const double q_max[NJ],
             double margin, double q_out[NJ]) {
  const double h = 1e-6, lambda = 1e-8;
  double q[NJ], x[6], e[6], J[6][NJ];
  int it, i, j, k;
  memcpy(q, q_near, sizeof q);
  for (it = 0; it < 500; ++it) {
    double A[6][6], y[6], z[6], err2 = 0.0, dq[NJ], g[NJ];
    if (fk_x(q, x)) return -1;
    for (i = 0; i < 6; ++i) {
      e[i] = i < 3 ? x_target[i] - x[i] : wrap(x_target[i] - x[i]);
      err2 += e[i] * e[i];
    }
    if (err2 < 1e-20) {
      for (j = 0; j < NJ; ++j)
        if (q[j] < q_min[j] + margin || q[j] > q_max[j] - margin) return -1;
      memcpy(q_out, q, sizeof q);
      return 0;
    }
    for (j = 0; j < NJ; ++j) { /* J = dx/dq by central differences */
      double qp[NJ], xp[6], xm[6];
      memcpy(qp, q, sizeof qp);
      qp[j] = q[j] + h;
      if (fk_x(qp, xp)) return -1;
      qp[j] = q[j] - h;
      if (fk_x(qp, xm)) return -1;
      for (i = 0; i < 6; ++i) J[i][j] = (i < 3 ? xp[i] - xm[i] : wrap(xp[i] - xm[i])) / (2.0 * h);
    }
    /* dq = J^T (J J^T + lambda I)^-1 e + (I - J^T (J J^T + lambda I)^-1 J) pull (q_near - q) */
    /* the pull towards q_near (leaking into the task through lambda) is dropped close to the target */
    for (j = 0; j < NJ; ++j) g[j] = err2 > 1e-12 ? 0.1 * (q_near[j] - q[j]) : 0.0;
    for (i = 0; i < 6; ++i) {
      z[i] = e[i];
      for (j = 0; j < NJ; ++j) z[i] -= J[i][j] * g[j];
      for (k = 0; k < 6; ++k) {
        A[i][k] = i == k ? lambda : 0.0;
        for (j = 0; j < NJ; ++j) A[i][k] += J[i][j] * J[k][j];
      }
    }
    memcpy(y, z, sizeof y);
    if (spd_solve6(A, y)) return -1;
    for (j = 0; j < NJ; ++j) {
      dq[j] = g[j];
      for (i = 0; i < 6; ++i) dq[j] += J[i][j] * y[i];
      q[j] += dq[j];
      if (q[j] < q_min[j]) q[j] = q_min[j];
      if (q[j] > q_max[j]) q[j] = q_max[j];
    }
  }
  return -1;
}
