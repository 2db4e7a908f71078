/* bench/plain_loop.c -- the MuJoCo twin and the generated runtime in one plain C loop (no Python).
 *
 * usage: plain_loop SCENE.xml SETUP.txt SECONDS OUT.json
 *
 * Built by bench/closed_loop.py against the robot's generated header (-DHICGEN_P=<prefix>
 * -DHICGEN_HEADER='"<prefix>.h"'), the generated static library and MuJoCo's C library from the
 * mujoco wheel. SCENE.xml is the twin (hicgen.sim.twin.build_spec, robot-side gravity compensation)
 * and SETUP.txt the numbers closed_loop.py computes for the same scenario as its Python loop: n, the
 * robot joints' qpos addresses, the F/T force and torque sensordata addresses, q0 (n), theta_ft (10),
 * x_des (6), F_des (3), s (3), the sensor bias (6). Each control period: q and the F/T reading (MuJoCo's
 * parent-on-hand wrench, negated: twin.ft_reading_to_w_meas, plus the bias), <prefix>_step_hic,
 * ctrl = tau, mj_step. Reports steps per wall second and the split between the controller and mj_step.
 */
#define _GNU_SOURCE
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include HICGEN_HEADER

#define CAT(a, b) a##b
#define XCAT(a, b) CAT(a, b)
#define FN(name) XCAT(HICGEN_P, XCAT(_, name))
#define TYPE(name) XCAT(HICGEN_P, XCAT(_, name))

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
  char err[1000];
  int n, i, f_adr, t_adr, adr[64];
  double q0[64], theta[10], bias[6], q[64], w[6], tau[64], sim_s, t_ctrl = 0, t_phys = 0, t0, t1, t2, wall;
  long steps, k;
  unsigned status_or = 0;
  FILE *f;
  mjModel *m;
  mjData *d;
  TYPE(params) p;
  TYPE(hic_ref) ref;
  static TYPE(controller) c;
  TYPE(diagnostics) diag;
  if (argc != 5) { fprintf(stderr, "usage: %s SCENE.xml SETUP.txt SECONDS OUT.json\n", argv[0]); return 2; }
  m = mj_loadXML(argv[1], NULL, err, sizeof err);
  if (!m) { fprintf(stderr, "plain_loop: %s: %s\n", argv[1], err); return 2; }
  d = mj_makeData(m);
  f = fopen(argv[2], "r");
  if (!f || fscanf(f, "%d", &n) != 1 || n > 64) { fprintf(stderr, "plain_loop: %s: bad setup\n", argv[2]); return 2; }
  for (i = 0; i < n; ++i) if (fscanf(f, "%d", &adr[i]) != 1) return 2;
  if (fscanf(f, "%d %d", &f_adr, &t_adr) != 2) return 2;
  for (i = 0; i < n; ++i) if (fscanf(f, "%lf", &q0[i]) != 1) return 2;
  for (i = 0; i < 10; ++i) if (fscanf(f, "%lf", &theta[i]) != 1) return 2;
  for (i = 0; i < 6; ++i) if (fscanf(f, "%lf", &ref.x_des[i]) != 1) return 2;
  for (i = 0; i < 3; ++i) if (fscanf(f, "%lf", &ref.F_des[i]) != 1) return 2;
  for (i = 0; i < 3; ++i) if (fscanf(f, "%lf", &ref.s[i]) != 1) return 2;
  for (i = 0; i < 6; ++i) if (fscanf(f, "%lf", &bias[i]) != 1) return 2;
  fclose(f);
  for (i = 0; i < 6; ++i) ref.xd_des[i] = ref.xdd_des[i] = 0;
  FN(default_params)(&p);
  for (i = 0; i < 10; ++i) p.theta_ft[i] = theta[i];
  if (FN(init)(&c, &p, NULL)) { fprintf(stderr, "plain_loop: init failed\n"); return 2; }
  for (i = 0; i < n; ++i) d->qpos[adr[i]] = q0[i];
  mj_forward(m, d);
  sim_s = atof(argv[3]);
  steps = (long)(sim_s / m->opt.timestep + 0.5);
  t0 = now_s();
  for (k = 0; k < steps; ++k) {
    t1 = now_s();
    for (i = 0; i < n; ++i) q[i] = d->qpos[adr[i]];
    for (i = 0; i < 3; ++i) {
      w[i] = -d->sensordata[f_adr + i] + bias[i];
      w[3 + i] = -d->sensordata[t_adr + i] + bias[3 + i];
    }
    status_or |= FN(step_hic)(&c, q, w, &ref, tau);
    for (i = 0; i < n; ++i) d->ctrl[i] = tau[i];
    t2 = now_s();
    mj_step(m, d);
    t_ctrl += t2 - t1;
    t_phys += now_s() - t2;
  }
  wall = now_s() - t0;
  FN(get_diagnostics)(&c, &diag);
  f = fopen(argv[4], "w");
  if (!f) { perror(argv[4]); return 2; }
  fprintf(f, "{\"steps\": %ld, \"simulated_s\": %.6f, \"wall_s\": %.6f, \"steps_per_s\": %.1f, \"sim_s_per_wall_s\": %.3f, "
             "\"per_step_us\": {\"total\": %.3f, \"controller\": %.3f, \"mj_step\": %.3f}, \"status_or\": %u, "
             "\"final_ws_F\": [%.6f, %.6f, %.6f]}\n",
          steps, steps * m->opt.timestep, wall, steps / wall, steps * m->opt.timestep / wall, 1e6 * wall / steps,
          1e6 * t_ctrl / steps, 1e6 * t_phys / steps, status_or, diag.ws_F[0], diag.ws_F[1], diag.ws_F[2]);
  fclose(f);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
