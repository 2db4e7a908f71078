/* fuzz_runtime.c -- checks the generated runtime's claims under adversarial inputs.
 *
 * Built per robot (fuzz/run.py): -DROBOT=<prefix> -DNJ=<joints> -DQ0={q_home}, -include <prefix>_law.h
 * and <prefix>.h. Two drivers: `main` draws operations from a seeded PRNG (gcc, ASan + UBSan, valgrind),
 * and LLVMFuzzerTestOneInput reads them from libFuzzer's bytes (clang -fsanitize=fuzzer).
 *
 * Operations: step_hic / step_approach with q, w_meas and references drawn from a mix of a nominal
 * smooth motion, noise, glitches and special values (NaN, +-Inf, +-DBL_MAX, denormals, 0, huge);
 * set_params / init with mutated parameters (in and out of range); clear_faults; tare_start;
 * approach_start. After every call it checks the claims of the header:
 *   C1 the torque is finite and within the robot's torque limits (tau_max's upper bound);
 *   C2 without a fault, |tau - tau_prev| <= tau_rate_max dt (rate limit), and |tau| <= tau_max once
 *      tau_max has been stable long enough to be reached;
 *   C3 a step that brakes outputs the braking torque of the diagnostics' state at once (not rate-limited):
 *      C qd [+ G] - B safe_damping qd + viscous compensation, saturated;
 *   C4 every diagnostics value is finite (no state stays non-finite);
 *   C5 a parameter set outside its bounds is refused (BAD_PARAMS) and changes nothing;
 *   C6 after clear_faults and nominal inputs the controller runs without a latched fault (recovery);
 *   C7 every fault bit comes with a reaction, and zero torque only without valid params or state.
 * Exit 1 on the first violation (with the operation trace), 0 otherwise; prints per-class step times.
 */
#include <math.h>
#include <float.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CAT2(a, b) a##_##b
#define CAT(a, b) CAT2(a, b)
#define F(name) CAT(ROBOT, name)
#define STR2(x) #x
#define STR(x) STR2(x)

typedef F(controller) controller_t;
typedef F(params) params_t;
typedef F(hic_ref) ref_t;
typedef F(diagnostics) diag_t;

/* ------------------------------------------------------------------ input source */
typedef struct {
  const uint8_t *data; size_t size, pos;  /* libFuzzer bytes, or NULL for the PRNG */
  uint64_t s;
} src_t;

static uint64_t next_u64(src_t *r) {
  if (r->data) {
    uint64_t v = 0;
    size_t i;
    for (i = 0; i < 8; ++i) v = (v << 8) | (r->pos < r->size ? r->data[r->pos++] : 0u);
    return v;
  }
  r->s ^= r->s << 13; r->s ^= r->s >> 7; r->s ^= r->s << 17; /* xorshift64 */
  return r->s;
}
static int exhausted(const src_t *r) { return r->data && r->pos >= r->size; }
static double unif(src_t *r) { return (double)(next_u64(r) >> 11) / 9007199254740992.0; }
static double gauss(src_t *r) {
  double u = unif(r) + 1e-300, v = unif(r);
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

static double special(src_t *r) {
  static const double vals[] = {0.0, -0.0, 1e-310, -4.9e-324, 2.2e-308, 1e-300, 1e300, -1e300, DBL_MAX, -DBL_MAX,
                                1.7e308, 25.0, -25.0, 1e-2, 1.0};
  const unsigned k = (unsigned)(next_u64(r) % 18u);
  if (k == 15) return NAN;
  if (k == 16) return INFINITY;
  if (k == 17) return -INFINITY;
  return vals[k];
}

/* how often each claim was actually checked (a claim never exercised proves nothing) */
static long n_checked[8];

/* ------------------------------------------------------------------ the rig */
typedef struct {
  controller_t c;
  params_t p, p_default;
  double theta_true[10]; /* the simulated payload and bias the readings come from (the controller's may differ) */
  double t, q_nom[NJ], q0[NJ], tau_prev[NJ], w_nom[6];
  int stable_steps; /* steps since tau_max last changed */
  long calls, violations;
  char trace[64][160]; int ntrace;
} rig_t;

static void note(rig_t *g, const char *what) {
  snprintf(g->trace[g->ntrace % 64], sizeof g->trace[0], "%ld %s", g->calls, what);
  g->ntrace++;
}

static int fail(rig_t *g, const char *claim, const char *detail) {
  int i, n = g->ntrace < 64 ? g->ntrace : 64;
  fprintf(stderr, "VIOLATION %s after %ld calls: %s\nlast operations:\n", claim, g->calls, detail);
  for (i = 0; i < n; ++i) fprintf(stderr, "  %s\n", g->trace[(g->ntrace - n + i) % 64]);
  g->violations++;
  return 1;
}

static void nominal_q(rig_t *g, double q[NJ]) {
  int i;
  for (i = 0; i < NJ; ++i) q[i] = g->q0[i] + 0.2 * sin(0.7 * g->t + i) * (i % 2 ? 1.0 : -1.0);
}

/* the hand in free air at q, compensated exactly by theta: the runtime's own ft model, inverted */
static void nominal_w(rig_t *g, const double q[NJ], double w[6]) {
  double b_R_S[9], s_g[3];
  const double *th = g->theta_true;
  const double *arg[1];
  double *res[2];
  static casadi_real work_w[1024];
  static long long work_iw[64];
  arg[0] = q; res[0] = b_R_S; res[1] = s_g;
  F(ft_gravity)(arg, res, work_iw, work_w, 0);
  /* H(s_g) theta: f = m s_g + b_f, tau = -[s_g]x (m c) + b_tau */
  w[0] = th[0] * s_g[0] + th[4]; w[1] = th[0] * s_g[1] + th[5]; w[2] = th[0] * s_g[2] + th[6];
  w[3] = -(s_g[1] * th[3] - s_g[2] * th[2]) + th[7];
  w[4] = -(s_g[2] * th[1] - s_g[0] * th[3]) + th[8];
  w[5] = -(s_g[0] * th[2] - s_g[1] * th[1]) + th[9];
}

static int check_output(rig_t *g, const double tau[NJ], uint32_t st, int was_step) {
  diag_t d;
  const double *hi_tau;
  size_t off;
  int i, size, pi;
  char buf[160];
  F(get_diagnostics)(&g->c, &d);
  /* bounds of tau_max: find it in the parameter table */
  for (pi = 0; pi < F(param_count)(); ++pi) {
    const char *nm = F(param_info)(pi, &off, &size, 0, &hi_tau);
    if (strcmp(nm, "tau_max") == 0) break;
  }
  n_checked[1]++;
  for (i = 0; i < NJ; ++i) {
    if (!isfinite(tau[i])) return fail(g, "C1", "non-finite torque");
    if (fabs(tau[i]) > hi_tau[i] * (1.0 + 1e-12)) return fail(g, "C1", "torque beyond the robot's limit");
  }
  if (!was_step) return 0;
  n_checked[4]++;
  {
    const double *v = (const double *)((const char *)&d + offsetof(diag_t, q));
    const size_t nd = (sizeof d - offsetof(diag_t, q)) / sizeof(double);
    size_t k;
    for (k = 0; k < nd; ++k)
      if (!isfinite(v[k])) { snprintf(buf, sizeof buf, "diagnostics double %zu non-finite", k); return fail(g, "C4", buf); }
  }
  if (st & HICGEN_FAULT_MASK) {
    n_checked[7]++;
    if (d.reaction == HICGEN_REACTION_NONE) return fail(g, "C7", "fault without reaction");
  }
  if (!(st & HICGEN_NOT_INITIALIZED) && d.reaction != HICGEN_REACTION_BRAKE) {
    const double step = g->p.tau_rate_max * g->p.dt;
    n_checked[2]++;
    for (i = 0; i < NJ; ++i)
      if (fabs(tau[i] - g->tau_prev[i]) > step * (1.0 + 1e-9) + 1e-12) {
        snprintf(buf, sizeof buf, "joint %d jumped %g > %g without braking", i, fabs(tau[i] - g->tau_prev[i]), step);
        return fail(g, "C2", buf);
      }
    double hi_max = 0.0;
    for (i = 0; i < NJ; ++i) hi_max = fmax(hi_max, hi_tau[i]);
    if ((double)g->stable_steps * step > 2.0 * hi_max + 1.0)
      for (i = 0; i < NJ; ++i)
        if (fabs(tau[i]) > g->p.tau_max[i] * (1.0 + 1e-12)) return fail(g, "C2", "torque beyond a stable tau_max");
  }
  if (d.reaction == HICGEN_REACTION_BRAKE && !(st & HICGEN_NOT_INITIALIZED) && !d.have_state) {
    for (i = 0; i < NJ; ++i)
      if (tau[i] != 0.0) return fail(g, "C7", "braking without a state must be zero torque");
  }
  if (d.reaction == HICGEN_REACTION_BRAKE && !(st & HICGEN_NOT_INITIALIZED) && d.have_state) {
    /* C3: the braking torque of the state in the diagnostics, computed here through the law */
    double zero[NJ], K_d[NJ], expect[NJ];
    const double *arg[7];
    double *res[1];
    static casadi_real w[4096];
    static long long iw[256];
    memset(zero, 0, sizeof zero);
    for (i = 0; i < NJ; ++i) K_d[i] = g->p.safe_damping;
    arg[0] = d.q; arg[1] = d.qd; arg[2] = d.q; arg[3] = zero; arg[4] = zero; arg[5] = zero; arg[6] = K_d;
    res[0] = expect;
    if (F(approach_tau)(arg, res, iw, w, 0) == 0) {
      n_checked[3]++;
      for (i = 0; i < NJ; ++i) {
        double e = expect[i] + g->p.joint_viscous[i] * d.qd[i];
        if (!isfinite(e)) break;
        if (e > g->p.tau_max[i]) e = g->p.tau_max[i];
        if (e < -g->p.tau_max[i]) e = -g->p.tau_max[i];
        if (fabs(tau[i] - e) > 1e-9 * (1.0 + fabs(e))) {
          snprintf(buf, sizeof buf, "joint %d brakes with %.17g, the state says %.17g", i, tau[i], e);
          return fail(g, "C3", buf);
        }
      }
    }
  }
  memcpy(g->tau_prev, tau, sizeof g->tau_prev);
  return 0;
}

/* ------------------------------------------------------------------ timing per input class */
enum { CLASS_NOMINAL, CLASS_NOISY, CLASS_SPECIAL, CLASS_DENORMAL, NCLASS };
#ifndef FUZZ_LIBFUZZER /* printed by the standalone driver only */
static const char *class_name[NCLASS] = {"nominal", "noisy", "special", "denormal"};
#endif
static double tsum[NCLASS], tmax[NCLASS];
static long tcount[NCLASS];

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int op(rig_t *g, src_t *r) {
  double q[NJ], w[6], tau[NJ];
  ref_t ref;
  uint32_t st = 0;
  int i, cls = CLASS_NOMINAL;
  const unsigned kind = (unsigned)(next_u64(r) % 100u);
  char what[96];
  g->calls++;
  g->t += g->p.dt;
  nominal_q(g, q);
  memset(&ref, 0, sizeof ref);
  if (kind < 70) {                                   /* a HIC step with a perturbed input */
    const unsigned how = (unsigned)(next_u64(r) % 10u);
    nominal_w(g, q, w);
    for (i = 0; i < 6; ++i) w[i] += 1e-3 * gauss(r);
    ref.x_des[2] = 0.3; ref.F_des[2] = -5.0 * unif(r); ref.s[2] = unif(r) < 0.5 ? 1.0 : 0.0;
    if (how == 1) { q[next_u64(r) % NJ] += 1e-4 * gauss(r); cls = CLASS_NOISY; }
    if (how == 2) { q[next_u64(r) % NJ] = special(r); cls = CLASS_SPECIAL; }
    if (how == 3) { w[next_u64(r) % 6] = special(r); cls = CLASS_SPECIAL; }
    if (how == 4) { ((double *)&ref)[next_u64(r) % (sizeof ref / sizeof(double))] = special(r); cls = CLASS_SPECIAL; }
    if (how == 5) { for (i = 0; i < NJ; ++i) q[i] += 1e-310 * (double)(i % 3); for (i = 0; i < 6; ++i) w[i] += 4.9e-324; cls = CLASS_DENORMAL; }
    if (how == 6) { memset(w, 0, sizeof w); cls = CLASS_SPECIAL; }
    if (how == 7) { ref.F_des[2] = -1e6 * unif(r); }
    snprintf(what, sizeof what, "step_hic how=%u", how);
    note(g, what);
    {
      const double t0 = now();
      st = F(step_hic)(&g->c, q, w, &ref, tau);
      const double dtm = now() - t0;
      tsum[cls] += dtm; tcount[cls]++; if (dtm > tmax[cls]) tmax[cls] = dtm;
    }
    g->stable_steps++;
    return check_output(g, tau, st, 1);
  }
  if (kind < 80) {                                   /* an approach step, with or without the F/T */
    nominal_w(g, q, w);
    if (next_u64(r) % 4u == 0) q[next_u64(r) % NJ] = special(r);
    note(g, "step_approach");
    st = F(step_approach)(&g->c, q, (next_u64(r) & 1u) ? w : 0, tau);
    g->stable_steps++;
    return check_output(g, tau, st, 1);
  }
  if (kind < 86) {                                   /* set_params, in or out of range */
    params_t p = g->p, before;
    const int pi = (int)(next_u64(r) % (uint64_t)F(param_count)());
    size_t off; int size; const double *lo, *hi;
    const char *name = F(param_info)(pi, &off, &size, &lo, &hi);
    const int e = (int)(next_u64(r) % (uint64_t)size);
    const unsigned how = (unsigned)(next_u64(r) % 4u);
    double v;
    if (how == 0) v = lo[e] + unif(r) * (hi[e] - lo[e]);     /* in range (may break a constraint) */
    else if (how == 1) v = special(r);
    else if (how == 2) v = lo[e] - 1.0 - fabs(lo[e]);
    else v = hi[e] + 1.0 + fabs(hi[e]);
    if (!isfinite(hi[e] - lo[e])) v = special(r);
    ((double *)&p)[off + (size_t)e] = v;
    snprintf(what, sizeof what, "set_params %s[%d] = %g", name, e, v);
    note(g, what);
    F(get_params)(&g->c, &before);
    st = F(set_params)(&g->c, &p);
    {
      const int in_range = v >= lo[e] && v <= hi[e] && F(bad_param)(&p, 0) == 0;
      params_t after;
      F(get_params)(&g->c, &after);
      if (!in_range) n_checked[5]++;
      if (!in_range && st == 0) return fail(g, "C5", "an out-of-range parameter was accepted");
      if (!in_range && memcmp(&after, &before, sizeof after) != 0) return fail(g, "C5", "a refused set_params changed the parameters");
      if (st == 0) {
        if (strcmp(name, "tau_max") == 0 || strcmp(name, "tau_rate_max") == 0 || strcmp(name, "dt") == 0)
          g->stable_steps = 0;
        g->p = p;
      }
    }
    return 0;
  }
  if (kind < 90) {                                   /* defaults, clear, nominal steps: it recovers */
    int k;
    note(g, "set_params(defaults) + clear_faults + 300 nominal steps");
    if (F(set_params)(&g->c, &g->p_default) != 0) return fail(g, "C5", "the default parameters were refused");
    g->p = g->p_default;
    g->stable_steps = 0;
    F(clear_faults)(&g->c);
    for (k = 0; k < 300; ++k) {
      g->t += g->p.dt;
      nominal_q(g, q);
      nominal_w(g, q, w);
      for (i = 0; i < 6; ++i) w[i] += 1e-3 * gauss(r);
      ref.x_des[2] = 0.3;
      st = F(step_hic)(&g->c, q, w, &ref, tau);
      g->stable_steps++;
      if (check_output(g, tau, st, 1)) return 1;
    }
    /* C6: with the default parameters and nominal inputs, nothing stays latched */
    n_checked[6]++;
    if (st & (HICGEN_FAULT_MASK | HICGEN_FAULT_LATCHED)) {
      char buf[96];
      snprintf(buf, sizeof buf, "still latched 0x%08x after clear_faults and nominal steps", st);
      return fail(g, "C6", buf);
    }
    return 0;
  }
  if (kind < 93) { note(g, "tare_start"); F(tare_start)(&g->c, (uint32_t)(1u + next_u64(r) % 300u)); return 0; }
  if (kind < 97) {
    double qf[NJ];
    for (i = 0; i < NJ; ++i) qf[i] = q[i] + 0.1 * gauss(r);
    if (next_u64(r) % 3u == 0) qf[next_u64(r) % NJ] = special(r);
    note(g, "approach_start");
    F(approach_start)(&g->c, q, qf, 0.5 + 3.0 * unif(r));
    return 0;
  }
  {                                                  /* re-init, bumpless from the last output */
    note(g, "init(tau_last)");
    st = F(init)(&g->c, &g->p, g->tau_prev);
    if (st != 0) return fail(g, "C5", "init refused parameters that set_params had accepted");
    return 0;
  }
}

static int run(src_t *r, long n_ops) {
  static rig_t g;
  long k;
  memset(&g, 0, sizeof g);
  F(default_params)(&g.p);
  g.p.theta_ft[0] = 0.8; g.p.theta_ft[3] = 0.07; g.p.theta_ft[4] = -0.4; g.p.theta_ft[5] = 7.9;
  g.p_default = g.p;
  memcpy(g.theta_true, g.p.theta_ft, sizeof g.theta_true);
  {
    static const double q0[NJ] = Q0; /* a well-conditioned posture: the robot's q_home */
    memcpy(g.q0, q0, sizeof g.q0);
  }
  if (F(init)(&g.c, &g.p, 0) != 0) { fprintf(stderr, "init refused the default parameters\n"); return 2; }
  for (k = 0; k < n_ops && !exhausted(r); ++k)
    if (op(&g, r)) return 1;
  return 0;
}

#ifdef FUZZ_LIBFUZZER
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  src_t r;
  r.data = data; r.size = size; r.pos = 0; r.s = 0;
  if (run(&r, 100000) == 1) abort();
  return 0;
}
#else
int main(int argc, char **argv) {
  const long calls = argc > 1 ? atol(argv[1]) : 100000;
  const uint64_t seed = argc > 2 ? (uint64_t)atoll(argv[2]) : 1u;
  const long per_run = 20000;
  long done = 0, runs = 0;
  int c;
  while (done < calls) {
    src_t r;
    int rc;
    r.data = 0; r.size = r.pos = 0; r.s = 0x9E3779B97F4A7C15ull * (seed + (uint64_t)runs) | 1u;
    rc = run(&r, per_run);
    if (rc) return rc;
    done += per_run;
    runs++;
  }
  printf("%s: %ld operations in %ld runs, 0 claim violations; checks C1 %ld, C2 %ld, C3 %ld, C4 %ld, C5 %ld, "
         "C6 %ld, C7 %ld\n", STR(ROBOT), done, runs, n_checked[1], n_checked[2], n_checked[3], n_checked[4],
         n_checked[5], n_checked[6], n_checked[7]);
  printf("step_hic time by input class (us): ");
  for (c = 0; c < NCLASS; ++c)
    if (tcount[c]) printf("%s mean %.2f max %.2f (n %ld); ", class_name[c], 1e6 * tsum[c] / (double)tcount[c], 1e6 * tmax[c], tcount[c]);
  printf("\n");
  return 0;
}
#endif
