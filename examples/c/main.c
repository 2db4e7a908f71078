/* main.c -- the hicgen task as a plain-C closed loop: MuJoCo's C API (the plant) and the generated
 * runtime (the controller), no Python. The sequence of hicgen/sim/scenarios.py:
 *
 *   F/T payload calibration at a few wrist poses (<robot>_ftcal_*)
 *   -> approach: quintic joint trajectory to an IK pose above the object (<robot>_step_approach)
 *   -> guarded touch: descend slowly under position control until the compensated force exceeds 1 N
 *   -> press at 5 N (z force-controlled, s ramped) -> drag along x_ws until the object overhangs the
 *      table edge -> unload -> lift                                          (<robot>_step_hic)
 *
 * then prints the task result (force error statistics, overhang, faults) with the gates of
 * hicgen/sim/metrics.py, the step-time percentiles of the controller step alone and the simulated
 * seconds per wall second. Exit 0 when every gate passes, 1 when one fails, 2 on a setup error.
 *
 *   usage: hicgen_task [--scene generated/<robot>/scene.xml] [--seed N] [--noise 0|1] [--log run.csv]
 */
#include "hic.h"
#include "ik.h"
#include "plant.h"
#include "stats.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------ task parameters */
typedef struct {
  double F_des;               /* N pressed on the object */
  double damage_factor;       /* the force must stay under damage_factor F_des while pressing */
  double overhang;            /* m the object must stick out past the table edge */
  double drag_time, drag_margin;
  double hover;               /* approach target above the object top (m) */
  double approach_time;
  double descend_clearance;   /* position-controlled descent to this height above the object top (m) */
  double touch_speed;         /* guarded descent (m/s) */
  double touch_force;         /* N of compensated force that ends it */
  double touch_travel;        /* m below the descent's end without contact: give up */
  double press_time, settle_time, hold_time;
  double lift;
  int calibration_poses;
  double calibration_height, calibration_move, calibration_settle;
  int calibration_samples;
} task_params_t;

/* the values of hicgen/sim/scenarios.py's TaskParams where the phase is the same */
static const task_params_t TASK_DEFAULT = {
  .F_des = 5.0, .damage_factor = 1.5, .overhang = 0.05, .drag_time = 5.0, .drag_margin = 0.005, .hover = 0.03,
  .approach_time = 3.0, .descend_clearance = 0.01, .touch_speed = 0.005, .touch_force = 1.0, .touch_travel = 0.02,
  .press_time = 1.0, .settle_time = 0.5, .hold_time = 1.0, .lift = 0.05,
  .calibration_poses = 8, .calibration_height = 0.25, .calibration_move = 1.0, .calibration_settle = 0.4,
  .calibration_samples = 101,
};

/* wrist offsets (last three joints) from the calibration centre pose: S tilted in several directions */
static const double CAL_OFFSETS[10][3] = {{0, 0, 0}, {0, 0.6, 0}, {0, -0.6, 0}, {0.8, 0.5, 1.2}, {-0.8, 0.5, -1.2},
                                          {1.2, -0.5, 0.6}, {-1.2, -0.5, 2.0}, {0, 0.9, -1.5}, {0.5, -0.9, -0.8},
                                          {-0.4, 0.3, 2.6}};
/* the twin's F/T bias (hicgen/sim/sensor.py, identified on the Pisa setup) and an ATI Mini45's noise (N, Nm) */
static const double SENSOR_BIAS[6] = {-0.40, 7.88, -1.02, -0.749, -0.082, 0.013};
static const double SENSOR_NOISE[2] = {0.05, 0.0025};

/* ------------------------------------------------------------------------------ the loop */
#define MAX_PHASES 32

typedef struct {
  plant_t plant;
  HIC(controller) ctrl;
  HIC(params) par;
  task_params_t tp;
  int decimation;
  const char *phase;
  int n_phases;
  const char *phase_names[MAX_PHASES];
  double phase_t0[MAX_PHASES], phase_t1[MAX_PHASES];
  double t;                   /* control time (s) */
  /* what the report needs, per tick */
  double *step_us[2];         /* the controller step alone: [0] step_approach, [1] step_hic */
  size_t n_steps[2], cap;
  double *force_err_pct;      /* steady window (press hold and drag): |F_contact - |F_des|| / F_des */
  size_t n_err;
  double F_max, F_min, F_ref_max, drag_dev_max, att_err_max;
  int steady, drag;           /* flags of the current phase */
  uint32_t latched_any, status_any;
  FILE *log;
} task_t;

static void die(const char *msg) {
  fprintf(stderr, "hicgen_task: %s\n", msg);
  exit(2);
}

static void phase_begin(task_t *T, const char *name) {
  if (T->n_phases > 0) T->phase_t1[T->n_phases - 1] = T->t;
  if (T->n_phases < MAX_PHASES) {
    T->phase_names[T->n_phases] = name;
    T->phase_t0[T->n_phases] = T->t;
    T->n_phases++;
  }
  T->phase = name;
  T->steady = !strcmp(name, "press") || !strcmp(name, "drag");
  T->drag = !strcmp(name, "drag");
}

static void report_faults(task_t *T, uint32_t latched) {
  const uint32_t fresh = latched & ~T->latched_any;
  int b;
  if (!fresh) return;
  fprintf(stderr, "t = %.3f s (%s): fault latched:", T->t, T->phase);
  for (b = 0; b < 16; ++b)
    if ((fresh >> b) & 1u) fprintf(stderr, " %s", HIC(status_name)(b));
  fprintf(stderr, "\n");
}

/* After a step: log, update the report's statistics, apply the torque and step the physics. */
static void finish_tick(task_t *T, const double q[NJ], const double w[6], const double tau[NJ], uint32_t st,
                        double us, const HIC(hic_ref) *ref) {
  HIC(diagnostics) d;
  const double F_contact = plant_contact_force(&T->plant);
  int i;
  HIC(get_diagnostics)(&T->ctrl, &d);
  if (T->n_steps[0] + T->n_steps[1] == T->cap) {
    T->cap = T->cap ? 2 * T->cap : 65536;
    if (!(T->step_us[0] = realloc(T->step_us[0], T->cap * sizeof(double))) ||
        !(T->step_us[1] = realloc(T->step_us[1], T->cap * sizeof(double))) ||
        !(T->force_err_pct = realloc(T->force_err_pct, T->cap * sizeof(double))))
      die("out of memory");
  }
  T->step_us[ref != 0][T->n_steps[ref != 0]++] = us;
  report_faults(T, d.latched);
  T->latched_any |= d.latched;
  T->status_any |= st;
  if (ref) {
    const double F_ref = fabs(ref->F_des[2]);
    for (i = 3; i < 6; ++i) {
      const double e = fabs(atan2(sin(ref->x_des[i] - d.x[i]), cos(ref->x_des[i] - d.x[i])));
      if (e > T->att_err_max) T->att_err_max = e;
    }
    if (T->steady) {
      T->force_err_pct[T->n_err++] = 100.0 * fabs(F_contact - F_ref) / T->tp.F_des;
      if (F_contact > T->F_max) T->F_max = F_contact;
      if (F_contact < T->F_min) T->F_min = F_contact;
      if (F_ref > T->F_ref_max) T->F_ref_max = F_ref;
    }
    if (T->drag) /* x, y tracking error against the designed yield c F / K of the impedance */
      for (i = 0; i < 2; ++i) {
        const double dev = fabs(ref->x_des[i] - d.x[i] - T->par.c[i] * d.ws_F[i] / T->par.K[i]);
        if (dev > T->drag_dev_max) T->drag_dev_max = dev;
      }
  }
  if (T->log) {
    double o[4];
    plant_object_ws(&T->plant, o);
    fprintf(T->log, "%.4f,%s,%u,%.6g,%.6g,%.6g,%.6g", T->t, T->phase, st, F_contact, ref ? ref->F_des[2] : NAN,
            d.ws_F[2], o[0]);
    for (i = 0; i < 6; ++i) fprintf(T->log, ",%.6g", d.x[i]);
    for (i = 0; i < 6; ++i) fprintf(T->log, ",%.6g", ref ? ref->x_des[i] : NAN);
    for (i = 0; i < 6; ++i) fprintf(T->log, ",%.6g", w[i]);
    for (i = 0; i < NJ; ++i) fprintf(T->log, ",%.6g", q[i]);
    for (i = 0; i < NJ; ++i) fprintf(T->log, ",%.6g", tau[i]);
    fprintf(T->log, "\n");
  }
  plant_apply(&T->plant, tau);
  for (i = 0; i < T->decimation; ++i) plant_step(&T->plant); /* zero-order hold between control ticks */
  T->t += T->par.dt;
}

/* One control tick of the approach phase; q and w get the sample the controller saw. */
static uint32_t tick_approach(task_t *T, double q[NJ], double w[6]) {
  double tau[NJ];
  int64_t t0;
  uint32_t st;
  plant_q(&T->plant, q);
  plant_ft_reading(&T->plant, w);
  t0 = now_ns();
  st = HIC(step_approach)(&T->ctrl, q, w, tau);
  finish_tick(T, q, w, tau, st, 1e-3 * (double)(now_ns() - t0), 0);
  return st;
}

static uint32_t tick_hic(task_t *T, const HIC(hic_ref) *ref) {
  double q[NJ], w[6], tau[NJ];
  int64_t t0;
  uint32_t st;
  plant_q(&T->plant, q);
  plant_ft_reading(&T->plant, w);
  t0 = now_ns();
  st = HIC(step_hic)(&T->ctrl, q, w, ref, tau);
  finish_tick(T, q, w, tau, st, 1e-3 * (double)(now_ns() - t0), ref);
  return st;
}

static int ticks(const task_t *T, double seconds) { return (int)floor(seconds / T->par.dt + 0.5); }

/* Quintic joint move to q_f in T_move (longer when the peak speed 1.875 |dq| / T would pass 80 % of
 * qd_max), then `hold` seconds at q_f. With avg: q and w averaged over n_avg ticks from avg_from s
 * after the move's end (static calibration readings). */
static void joint_move(task_t *T, const double q_f[NJ], double T_move, double hold, const char *name,
                       double avg_from, int n_avg, double q_avg[NJ], double w_avg[6]) {
  double q0[NJ], q[NJ], w[6];
  int i, k, n, count = 0;
  uint32_t st;
  plant_q(&T->plant, q0);
  for (i = 0; i < NJ; ++i) {
    const double T_min = 1.875 * fabs(q_f[i] - q0[i]) / (0.8 * T->par.qd_max[i]);
    if (T_min > T_move) T_move = T_min;
  }
  if ((st = HIC(approach_start)(&T->ctrl, q0, q_f, T_move)) != 0) die("approach_start refused the move");
  phase_begin(T, name);
  if (q_avg) {
    memset(q_avg, 0, NJ * sizeof(double));
    memset(w_avg, 0, 6 * sizeof(double));
  }
  n = ticks(T, T_move + hold);
  for (k = 0; k < n; ++k) {
    const double t = k * T->par.dt;
    tick_approach(T, q, w);
    if (q_avg && t >= T_move + avg_from - 1e-9 && count < n_avg) {
      for (i = 0; i < NJ; ++i) q_avg[i] += q[i];
      for (i = 0; i < 6; ++i) w_avg[i] += w[i];
      ++count;
    }
  }
  if (q_avg) {
    if (count == 0) die("joint_move: no samples averaged (hold too short)");
    for (i = 0; i < NJ; ++i) q_avg[i] /= count;
    for (i = 0; i < 6; ++i) w_avg[i] /= count;
  }
}

static double smooth3(double r) { /* cubic smooth step (the seed's force trajectories) */
  r = r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
  return r * r * (3.0 - 2.0 * r);
}

static void hold_ref(HIC(hic_ref) *r, const double x[6]) {
  memset(r, 0, sizeof *r);
  memcpy(r->x_des, x, sizeof r->x_des);
}

static HIC(diagnostics) diagnostics(const task_t *T) {
  HIC(diagnostics) d;
  HIC(get_diagnostics)(&T->ctrl, &d);
  return d;
}

/* ------------------------------------------------------------------------------ phases */
typedef struct {
  int poses;
  double mass, mass_true, com_err, condition;
} calibration_t;

static calibration_t calibrate(task_t *T, const double q_home[NJ]) {
  const task_params_t *tp = &T->tp;
  const double x_c[6] = {T->plant.object_xy_ws[0], T->plant.object_xy_ws[1], tp->calibration_height, 0, 0, 0};
  double q_c[NJ], q_avg[NJ], w_avg[6], com_true[3];
  HIC(ftcal) cal;
  HIC(ftcal_result) res;
  calibration_t out;
  int p, i, rc;
  static char names[10][24];
  if (ik_solve(x_c, q_home, T->par.q_min, T->par.q_max, 0.05, q_c)) die("no IK solution for the calibration pose");
  HIC(ftcal_reset)(&cal);
  for (p = 0; p < tp->calibration_poses && p < 10; ++p) {
    double q[NJ], x[6];
    memcpy(q, q_c, sizeof q);
    for (i = 0; i < 3; ++i) q[NJ - 3 + i] += CAL_OFFSETS[p][i];
    for (i = 0; i < NJ; ++i) {
      if (q[i] < T->par.q_min[i] + 0.05) q[i] = T->par.q_min[i] + 0.05;
      if (q[i] > T->par.q_max[i] - 0.05) q[i] = T->par.q_max[i] - 0.05;
    }
    if (fk_x(q, x) || x[2] < 0.08) continue; /* contact-free: the hand well above the table */
    snprintf(names[p], sizeof names[p], "calibration %d", p);
    joint_move(T, q, tp->calibration_move, tp->calibration_settle + tp->calibration_samples * T->par.dt, names[p],
               tp->calibration_settle, tp->calibration_samples, q_avg, w_avg);
    if ((rc = HIC(ftcal_add)(&cal, q_avg, w_avg)) != 0) {
      fprintf(stderr, "ftcal_add: %s\n", HIC(ftcal_error)(rc));
      exit(2);
    }
  }
  if ((rc = HIC(ftcal_solve)(&cal, 0.0, &res)) != 0) {
    fprintf(stderr, "hicgen_task: payload calibration refused: %s (%d poses, condition %.3g)\n", HIC(ftcal_error)(rc),
            res.poses, res.condition);
    exit(2);
  }
  plant_payload_truth(&T->plant, &out.mass_true, com_true);
  out.poses = res.poses;
  out.mass = res.mass;
  out.condition = res.condition;
  out.com_err = sqrt((res.com[0] - com_true[0]) * (res.com[0] - com_true[0]) +
                     (res.com[1] - com_true[1]) * (res.com[1] - com_true[1]) +
                     (res.com[2] - com_true[2]) * (res.com[2] - com_true[2]));
  memcpy(T->par.theta_ft, res.theta, sizeof T->par.theta_ft); /* the payload estimate goes to the runtime */
  if (HIC(set_params)(&T->ctrl, &T->par) != 0) die("set_params refused the payload estimate");
  return out;
}

typedef struct {
  double position_err, attitude_err;
} approach_t;

static approach_t approach(task_t *T, const double q_home[NJ]) {
  const double x_h[6] = {T->plant.object_xy_ws[0], T->plant.object_xy_ws[1],
                         T->plant.object_top_z_ws + T->tp.hover, 0, 0, 0};
  double q[NJ], q_f[NJ], x[6];
  approach_t out;
  int i;
  if (ik_solve(x_h, q_home, T->par.q_min, T->par.q_max, 0.05, q_f)) die("no IK solution above the object");
  joint_move(T, q_f, T->tp.approach_time, 0.5, "approach", 0, 0, 0, 0);
  plant_q(&T->plant, q);
  if (fk_x(q, x)) die("forward kinematics failed");
  out.position_err = sqrt((x[0] - x_h[0]) * (x[0] - x_h[0]) + (x[1] - x_h[1]) * (x[1] - x_h[1]) +
                          (x[2] - x_h[2]) * (x[2] - x_h[2]));
  out.attitude_err = 0.0;
  for (i = 3; i < 6; ++i) {
    const double e = fabs(atan2(sin(x[i]), cos(x[i])));
    if (e > out.attitude_err) out.attitude_err = e;
  }
  return out;
}

typedef struct {
  int touched;
  double z_touch, overhang, drag_distance;
} contact_t;

static contact_t contact_and_drag(task_t *T) {
  const task_params_t *tp = &T->tp;
  const double s_ramp = 1.0 / T->par.s_rate, F_end = -tp->F_des, F_light = -0.5;
  HIC(hic_ref) r;
  HIC(diagnostics) d;
  double q[NJ], x_hold[6], x_touch[6], x_end[6], sc, sd, sdd, o[4], F0, z0, z1;
  contact_t out = {0, 0, 0, 0};
  int k, n, above = 0;
  plant_q(&T->plant, q);
  if (fk_x(q, x_hold)) die("forward kinematics failed");
  x_hold[3] = x_hold[4] = x_hold[5] = 0.0; /* tool down */
  z0 = x_hold[2];
  z1 = tp->descend_clearance + T->plant.object_top_z_ws;

  phase_begin(T, "hic hold"); /* position control at the approach pose: the switch is bumpless */
  hold_ref(&r, x_hold);
  for (k = ticks(T, 0.3); k > 0; --k) tick_hic(T, &r);

  phase_begin(T, "descend"); /* position control, quintic, to a clearance above the object top */
  n = ticks(T, 1.0 + 0.2);
  for (k = 0; k < n; ++k) {
    HIC(quintic)(k * T->par.dt, 1.0, &sc, &sd, &sdd);
    hold_ref(&r, x_hold);
    r.x_des[2] = z0 + (z1 - z0) * sc;
    r.xd_des[2] = (z1 - z0) * sd;
    r.xdd_des[2] = (z1 - z0) * sdd;
    tick_hic(T, &r);
  }

  phase_begin(T, "touch"); /* guarded: down at touch_speed until the compensated force passes touch_force */
  hold_ref(&r, x_hold);
  r.x_des[2] = z1;
  r.xd_des[2] = -tp->touch_speed;
  while (r.x_des[2] > z1 - tp->touch_travel) {
    tick_hic(T, &r);
    d = diagnostics(T);
    above = -d.ws_F[2] > tp->touch_force ? above + 1 : 0; /* ws_F: force of the hand on the object, z up */
    if (above >= 3) {
      out.touched = 1;
      break;
    }
    r.x_des[2] -= tp->touch_speed * T->par.dt;
  }
  out.z_touch = r.x_des[2];
  if (!out.touched) return out;
  memcpy(x_touch, r.x_des, sizeof x_touch);
  F0 = d.ws_F[2];

  phase_begin(T, "press ramp"); /* z force-controlled (s ramps at s_rate), F_des from the touch force to F_end */
  hold_ref(&r, x_touch);
  r.s[2] = 1.0;
  n = ticks(T, s_ramp + tp->press_time + tp->settle_time);
  for (k = 0; k < n; ++k) {
    r.F_des[2] = F0 + (F_end - F0) * smooth3(k * T->par.dt / (s_ramp + tp->press_time));
    tick_hic(T, &r);
  }

  phase_begin(T, "press");
  r.F_des[2] = F_end;
  for (k = ticks(T, tp->hold_time); k > 0; --k) tick_hic(T, &r);

  /* drag along +x_ws until the object's far edge is past the table edge by `overhang` */
  plant_object_ws(&T->plant, o);
  out.drag_distance = T->plant.table_edge_x_ws + tp->overhang + tp->drag_margin -
                      (o[0] + fabs(cos(o[3])) * T->plant.object_half[0] + fabs(sin(o[3])) * T->plant.object_half[1]);
  phase_begin(T, "drag");
  n = ticks(T, tp->drag_time + tp->hold_time);
  for (k = 0; k < n; ++k) {
    HIC(quintic)(k * T->par.dt, tp->drag_time, &sc, &sd, &sdd);
    r.x_des[0] = x_touch[0] + out.drag_distance * sc;
    r.xd_des[0] = out.drag_distance * sd;
    r.xdd_des[0] = out.drag_distance * sdd;
    tick_hic(T, &r);
  }
  out.overhang = plant_overhang(&T->plant);
  memcpy(x_end, r.x_des, sizeof x_end);

  phase_begin(T, "unload"); /* down to a light touch */
  hold_ref(&r, x_end);
  r.s[2] = 1.0;
  n = ticks(T, 0.6);
  for (k = 0; k < n; ++k) {
    r.F_des[2] = F_end + (F_light - F_end) * smooth3(k * T->par.dt / 0.5);
    tick_hic(T, &r);
  }

  phase_begin(T, "lift"); /* back to position control at the height now, then up */
  d = diagnostics(T);
  x_end[2] = d.x[2];
  n = ticks(T, s_ramp + 1.5);
  for (k = 0; k < n; ++k) {
    const double t_up = k * T->par.dt - s_ramp;
    hold_ref(&r, x_end);
    r.F_des[2] = F_light;
    if (t_up > 0.0) {
      HIC(quintic)(t_up, 1.0, &sc, &sd, &sdd);
      r.x_des[2] += tp->lift * sc;
      r.xd_des[2] = tp->lift * sd;
      r.xdd_des[2] = tp->lift * sdd;
    }
    tick_hic(T, &r);
  }
  return out;
}

/* ------------------------------------------------------------------------------ report */
static int gate(const char *name, double value, const char *rel, double limit) {
  const int pass = !strcmp(rel, "<=") ? value <= limit : (!strcmp(rel, ">=") ? value >= limit : value > limit);
  printf("  %-32s %12.4g %s %-9.4g %s\n", name, value, rel, limit, pass ? "PASS" : "FAIL");
  return pass;
}

int main(int argc, char **argv) {
  const char *scene = "generated/" HIC_STR(ROBOT) "/scene.xml", *log_path = 0;
  static task_t T;
  calibration_t cal;
  approach_t app;
  contact_t con;
  char err[1200];
  double q_home[NJ], noise = 1.0, wall, sim_time;
  unsigned long long seed = 0;
  const char *bad;
  int i, idx, ok = 1;
  int64_t wall0;
  uint32_t st;

  setvbuf(stdout, 0, _IOLBF, 0); /* lines in order with stderr's fault messages */
  T.tp = TASK_DEFAULT;
  for (i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--scene") && i + 1 < argc) scene = argv[++i];
    else if (!strcmp(argv[i], "--seed") && i + 1 < argc) seed = strtoull(argv[++i], 0, 10);
    else if (!strcmp(argv[i], "--noise") && i + 1 < argc) noise = atof(argv[++i]);
    else if (!strcmp(argv[i], "--log") && i + 1 < argc) log_path = argv[++i];
    else {
      fprintf(stderr, "usage: %s [--scene generated/%s/scene.xml] [--seed N] [--noise 0|1] [--log run.csv]\n",
              argv[0], HIC_STR(ROBOT));
      return 2;
    }
  }

  /* the library this program runs with must be the one its headers describe */
  if (strcmp(HIC(build_id)(), HIC_BUILD_ID) != 0 || HIC(abi_version)() != HIC_ABI_VERSION ||
      HIC(sizeof_controller)() != sizeof(HIC(controller)) || HIC(sizeof_params)() != sizeof(HIC(params)))
    die("the library does not match its headers (rebuild: make lib)");
  if (plant_load(&T.plant, scene, NJ, err, (int)sizeof err)) die(err);
  if (plant_reset_home(&T.plant)) die("scene has no keyframe \"home\"");
  plant_set_sensor(&T.plant, SENSOR_BIAS, SENSOR_NOISE[0] * noise, SENSOR_NOISE[1] * noise, seed);
  plant_q(&T.plant, q_home);

  HIC(default_params)(&T.par); /* the config's [controller] values, as generated */
  T.decimation = (int)floor(T.par.dt / plant_timestep(&T.plant) + 0.5);
  if (T.decimation < 1 || fabs(T.decimation * plant_timestep(&T.plant) - T.par.dt) > 1e-12)
    die("the control period is not a multiple of the scene's timestep");
  if ((st = HIC(init)(&T.ctrl, &T.par, 0)) != 0) {
    bad = HIC(bad_param)(&T.par, &idx);
    fprintf(stderr, "hicgen_task: init refused (status 0x%08x): parameter %s[%d]\n", st, bad ? bad : "?", idx);
    return 2;
  }
  if (log_path) {
    if (!(T.log = fopen(log_path, "w"))) die("cannot write the log");
    fprintf(T.log, "t,phase,status,F_contact,F_des_z,ws_F_z,object_x,x0,x1,x2,x3,x4,x5,"
                   "x_des0,x_des1,x_des2,x_des3,x_des4,x_des5,w0,w1,w2,w3,w4,w5");
    for (i = 0; i < NJ; ++i) fprintf(T.log, ",q%d", i);
    for (i = 0; i < NJ; ++i) fprintf(T.log, ",tau%d", i);
    fprintf(T.log, "\n");
  }
  printf("hicgen plain-C closed loop: robot %s (%d joints), runtime ABI %u, build %s, hicgen %s, MuJoCo %s\n",
         HIC_STR(ROBOT), NJ, HIC(abi_version)(), HIC(build_id)(), HIC_HICGEN_VERSION, mj_versionString());
  printf("scene %s: physics %.4g ms, control %.4g Hz; F/T bias + noise (x%.3g), seed %llu\n", scene,
         1e3 * plant_timestep(&T.plant), 1.0 / T.par.dt, noise, seed);

  T.F_min = HUGE_VAL;
  wall0 = now_ns();
  cal = calibrate(&T, q_home);
  app = approach(&T, q_home);
  con = contact_and_drag(&T);
  phase_begin(&T, "end");
  wall = 1e-9 * (double)(now_ns() - wall0);
  sim_time = plant_time(&T.plant);
  if (T.log) fclose(T.log);

  printf("phases:");
  for (i = 0; i + 1 < T.n_phases; ++i) { /* the calibration poses as one phase */
    const int cal_pose = !strncmp(T.phase_names[i], "calibration ", 12);
    if (cal_pose && i + 1 < T.n_phases && !strncmp(T.phase_names[i + 1], "calibration ", 12)) continue;
    printf(" %s %.2f-%.2f s%s", cal_pose ? "calibration" : T.phase_names[i], cal_pose ? 0.0 : T.phase_t0[i],
           T.phase_t1[i], i + 2 < T.n_phases ? "," : "\n");
  }
  printf("calibration: %d poses, condition %.3g, mass %.4f kg (true %.4f), CoM error %.3f mm\n", cal.poses,
         cal.condition, cal.mass, cal.mass_true, 1e3 * cal.com_err);
  printf("touch: %s at z_des %.2f mm above the object top\n", con.touched ? "contact" : "NO CONTACT",
         1e3 * (con.z_touch - T.plant.object_top_z_ws));
  printf("drag: %.1f mm along x_ws; object overhangs the table edge by %.1f mm\n", 1e3 * con.drag_distance,
         1e3 * con.overhang);

  printf("warnings seen:");
  for (i = 16; i < 31; ++i)
    if ((T.status_any >> i) & 1u) printf(" %s", HIC(status_name)(i));
  printf("\n");
  printf("task result (gates of hicgen/sim/metrics.py):\n");
  ok &= gate("calibration_mass_error_pct", 100.0 * fabs(cal.mass - cal.mass_true) / cal.mass_true, "<=", 1.0);
  ok &= gate("calibration_com_error_mm", 1e3 * cal.com_err, "<=", 2.0);
  ok &= gate("approach_position_error_mm", 1e3 * app.position_err, "<=", 1.0);
  ok &= gate("approach_attitude_error_rad", app.attitude_err, "<=", 0.01);
  ok &= gate("touch_detected", con.touched, ">=", 1);
  if (con.touched) {
    ok &= gate("force_error_median_pct", quantile(T.force_err_pct, T.n_err, 0.5), "<=", 2.0);
    ok &= gate("force_error_p99_pct", quantile(T.force_err_pct, T.n_err, 0.99), "<=", 5.0);
    ok &= gate("force_error_max_pct", max_of(T.force_err_pct, T.n_err), "<=", 5.0);
    ok &= gate("force_max_over_damage_limit", T.F_max / (T.tp.damage_factor * T.F_ref_max), "<=", 1.0);
    ok &= gate("force_min_N", T.F_min, ">", 0.0);
    ok &= gate("drag_compliance_deviation_mm", 1e3 * T.drag_dev_max, "<=", 1.0);
    ok &= gate("attitude_error_rad", T.att_err_max, "<=", 0.02);
    ok &= gate("overhang_m", con.overhang, ">=", T.tp.overhang);
  }
  ok &= gate("faults", (double)(T.latched_any & HICGEN_FAULT_MASK), "<=", 0);

  for (i = 1; i >= 0; --i) {
    const double *v = T.step_us[i];
    const size_t n = T.n_steps[i];
    printf("step time of %s alone (%zu steps): p50 %.2f us, p99 %.2f us, p99.9 %.2f us, max %.2f us\n",
           i ? "step_hic     " : "step_approach", n, quantile(v, n, 0.5), quantile(v, n, 0.99), quantile(v, n, 0.999),
           max_of(v, n));
  }
  printf("simulated seconds per wall second: %.1f (%.2f s simulated in %.2f s)\n", sim_time / wall, sim_time, wall);
  printf("%s\n", ok ? "RESULT PASS" : "RESULT FAIL");
  free(T.step_us[0]);
  free(T.step_us[1]);
  free(T.force_err_pct);
  plant_free(&T.plant);
  return ok ? 0 : 1;
}
