/* bench/harness.c -- one timing loop for every C/C++ candidate of `make bench`.
 *
 * usage: harness STATES OUT.json BATCHES CALLS PREFIX GENLIST STEPS PINB.so URDF ARM_URDF S E L4 L5
 *                [PROFILE_CANDIDATE PROFILE_CALLS]
 *
 * GENLIST: label=lib.so,label=lib.so,... the generated library built with several flag sets (same
 * sources); the first is the reference every law candidate is checked against (the default build).
 * STEPS: comma list of the labels whose runtime steps are timed too, or "-". L4, L5: the elbow task's
 * null-space frames, or "-" (posture task).
 * STATES (written by bench/run.py, float64): a header, K random law states (hic_tau and approach_tau
 * inputs in the generated functions' order) and K_rt samples of a smooth 1 kHz joint path for the
 * runtime steps. The generated libraries and the Pinocchio baselines are dlopen'ed (RTLD_LOCAL |
 * RTLD_DEEPBIND: the same symbol names coexist); every candidate is called through one function
 * pointer, so they all pay the same call overhead.
 *
 * 1. Check: every candidate runs on every state; its outputs are compared with the generated -O2
 *    law (relative deviation ||a - b|| / ||b|| per output, max over states).
 * 2. Time: BATCHES rounds; in each round every candidate runs one batch of CALLS calls on the
 *    rotating states, timed with clock_gettime(CLOCK_MONOTONIC); the candidate order rotates from
 *    round to round, so the candidates interleave (A B C D, B C D A, ...) and slow drift of the
 *    shared machine cancels in the ratios. Writes the per-call ns of every batch (run.py takes
 *    median, min, max) and the deviations.
 * With PROFILE_CANDIDATE, runs that candidate for PROFILE_CALLS calls and exits (for callgrind).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NJ 7
#define MAX_HIC_IN 32
#define N_HIC_OUT 8
#define N_APP_IN 7
/* header: magic, n, K, hic_len, app_len, K_rt, gravity, b_p_ws (3), b_R_ws (9), n_hic_in, null_task
 * (0 elbow, 1 posture), n_null_inputs, then the n_hic_in input sizes */
#define HDR0 22
#define MAXC 32
#define MAXLIB 8

static int N_HIC_IN, HDR;
static int hic_in_sz[MAX_HIC_IN]; /* from the states header (the generated function's input sizes) */
static const int hic_out_sz[N_HIC_OUT] = {NJ, 6, 6, 6, 3, 1, 1, 1};
static const char *hic_out_name[N_HIC_OUT] = {"tau", "x", "xd", "a_cmd", "ws_F", "pivot_min", "cos_theta",
                                              "cos_theta_null"};
static int HIC_IN_LEN;
#define HIC_OUT_LEN (NJ + 6 * 3 + 3 + 3)
#define APP_IN_LEN (7 * NJ)
#define RT_LEN (NJ + 6 + 24)

typedef int (*casadi_fn)(const double **, double **, long long *, double *, int);
typedef int (*pinb_fn)(void *, const double *const *, double *const *);
typedef void *(*pinb_create_fn)(const char *, const char *, const char *, const char *, const char *, const char *,
                                const double *, const double *, int, int, int);
typedef unsigned long (*sizeof_fn)(void);
typedef void (*default_params_fn)(void *);
typedef unsigned (*init_fn)(void *, const void *, const double *);
typedef unsigned (*approach_start_fn)(void *, const double *, const double *, double);
typedef unsigned (*step_hic_fn)(void *, const double *, const double *, const void *, double *);
typedef unsigned (*step_approach_fn)(void *, const double *, const double *, double *);

enum kind { LAW_C, LAW_PIN, STEP_HIC, STEP_APP };

typedef struct {
  const char *name, *group, *ref; /* ref: the candidate whose outputs this one is checked against */
  enum kind kind;
  int hic;                        /* 1: hic_tau inputs/outputs, 0: approach_tau */
  casadi_fn cf;
  pinb_fn pf;
  void *ctx;                      /* pinb context or runtime controller */
  step_hic_fn step_hic;
  step_approach_fn step_app;
  long long iw[8];
  double w[1024];
  double *out;                    /* K x out_len */
  double *ns;                     /* per batch */
  unsigned status_or;
  int cursor;                     /* position on the runtime path */
  double dev_max[N_HIC_OUT];
  double *tau_dev;                /* per state: ||tau - tau_ref|| / ||tau_ref|| */
} cand;

static int K, K_RT;
static double *states, *hic_in, *app_in, *rt_path;
static const double *(*hic_arg)[MAX_HIC_IN], *(*app_arg)[N_APP_IN];

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void *must_dlopen(const char *path) {
  void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
  if (!h) { fprintf(stderr, "harness: %s\n", dlerror()); exit(2); }
  return h;
}

static void *sym(void *h, const char *prefix, const char *name) {
  char buf[256];
  void *p;
  snprintf(buf, sizeof buf, "%s%s", prefix, name);
  p = dlsym(h, buf);
  if (!p) { fprintf(stderr, "harness: missing symbol %s\n", buf); exit(2); }
  return p;
}

static int out_len(const cand *c) { return c->hic ? HIC_OUT_LEN : NJ; }

/* Run calls [start, start + n) of candidate c on the rotating states. */
static void run(cand *c, long start, long n) {
  long j;
  double *res[N_HIC_OUT];
  int o, off;
  switch (c->kind) {
  case LAW_C:
  case LAW_PIN:
    for (j = start; j < start + n; ++j) {
      const int i = (int)(j % K);
      double *out = c->out + (size_t)i * out_len(c);
      if (c->hic) {
        for (o = 0, off = 0; o < N_HIC_OUT; off += hic_out_sz[o++]) res[o] = out + off;
        if (c->kind == LAW_C) c->cf(hic_arg[i], res, c->iw, c->w, 0);
        else c->pf(c->ctx, hic_arg[i], res);
      } else {
        res[0] = out;
        if (c->kind == LAW_C) c->cf(app_arg[i], res, c->iw, c->w, 0);
        else c->pf(c->ctx, app_arg[i], res);
      }
    }
    break;
  case STEP_HIC:
  case STEP_APP:
    for (j = 0; j < n; ++j) {
      const double *s = rt_path + (size_t)c->cursor * RT_LEN;
      double *tau = c->out + (size_t)(c->cursor % K) * NJ;
      if (c->kind == STEP_HIC) c->status_or |= c->step_hic(c->ctx, s, s + NJ, s + NJ + 6, tau);
      else c->status_or |= c->step_app(c->ctx, s, NULL, tau);
      c->cursor = (c->cursor + 1) % K_RT;
    }
    break;
  }
}

static double norm_diff(const double *a, const double *b, int n, double *nb) {
  double d = 0, s = 0;
  int i;
  for (i = 0; i < n; ++i) { d += (a[i] - b[i]) * (a[i] - b[i]); s += b[i] * b[i]; }
  *nb = sqrt(s);
  return sqrt(d);
}

/* max over states of ||a - b|| / ||b|| per output (scalars near 0: absolute under 1e-300). */
static void deviations(cand *c, const cand *ref) {
  int i, o, off;
  for (o = 0; o < N_HIC_OUT; ++o) c->dev_max[o] = 0;
  for (i = 0; i < K; ++i) {
    const double *a = c->out + (size_t)i * out_len(c), *b = ref->out + (size_t)i * out_len(c);
    const int nout = c->hic ? N_HIC_OUT : 1;
    for (o = 0, off = 0; o < nout; off += hic_out_sz[o++]) {
      double nb, d = norm_diff(a + off, b + off, c->hic ? hic_out_sz[o] : NJ, &nb);
      double rel = d / (nb > 1e-300 ? nb : 1.0);
      if (o == 0) c->tau_dev[i] = rel;
      if (!(rel <= c->dev_max[o])) c->dev_max[o] = rel; /* NaN propagates */
    }
  }
}

int main(int argc, char **argv) {
  cand C[MAXC];
  int nc = 0, i, b, k, nlib = 0;
  long B, N;
  FILE *f;
  long nread, total;
  void *lib[MAXLIB], *pin;
  char *lib_label[MAXLIB];
  void *pctx;
  const char *prefix;
  char pfx[128], ref_name[80];
  if (argc != 15 && argc != 17) {
    fprintf(stderr, "usage: %s STATES OUT.json BATCHES CALLS PREFIX GENLIST STEPS PINB.so URDF ARM_URDF S E L4 L5 "
                    "[PROFILE_CANDIDATE PROFILE_CALLS]\n", argv[0]);
    return 2;
  }
  B = atol(argv[3]);
  N = atol(argv[4]);
  prefix = argv[5];

  /* ---- states */
  f = fopen(argv[1], "rb");
  if (!f) { perror(argv[1]); return 2; }
  fseek(f, 0, SEEK_END);
  total = ftell(f) / (long)sizeof(double);
  fseek(f, 0, SEEK_SET);
  states = malloc((size_t)total * sizeof(double));
  nread = (long)fread(states, sizeof(double), (size_t)total, f);
  fclose(f);
  N_HIC_IN = nread == total && total >= HDR0 ? (int)states[19] : 0;
  HDR = HDR0 + N_HIC_IN;
  if (N_HIC_IN < 16 || N_HIC_IN > MAX_HIC_IN) {
    fprintf(stderr, "harness: %s: bad states file (hic_tau with %d inputs)\n", argv[1], N_HIC_IN);
    return 2;
  }
  if (total >= HDR)
    for (i = 0, HIC_IN_LEN = 0; i < N_HIC_IN; ++i) HIC_IN_LEN += hic_in_sz[i] = (int)states[HDR0 + i];
  if (nread != total || total < HDR || (int)states[1] != NJ || (int)states[3] != HIC_IN_LEN ||
      (int)states[4] != APP_IN_LEN || hic_in_sz[0] != NJ || hic_in_sz[1] != NJ) {
    fprintf(stderr, "harness: %s: bad states file (need n = %d)\n", argv[1], NJ);
    return 2;
  }
  K = (int)states[2];
  K_RT = (int)states[5];
  if (total != HDR + (long)K * (HIC_IN_LEN + APP_IN_LEN) + (long)K_RT * RT_LEN) {
    fprintf(stderr, "harness: %s: size mismatch\n", argv[1]);
    return 2;
  }
  hic_in = states + HDR;
  app_in = hic_in + (size_t)K * HIC_IN_LEN;
  rt_path = app_in + (size_t)K * APP_IN_LEN;
  hic_arg = malloc(sizeof *hic_arg * (size_t)K);
  app_arg = malloc(sizeof *app_arg * (size_t)K);
  for (i = 0; i < K; ++i) {
    int a, off;
    for (a = 0, off = 0; a < N_HIC_IN; off += hic_in_sz[a++]) hic_arg[i][a] = hic_in + (size_t)i * HIC_IN_LEN + off;
    for (a = 0; a < N_APP_IN; ++a) app_arg[i][a] = app_in + (size_t)i * APP_IN_LEN + a * NJ;
  }

  /* ---- candidates */
  {
    char *list = strdup(argv[6]), *tok, *save = NULL;
    for (tok = strtok_r(list, ",", &save); tok && nlib < MAXLIB; tok = strtok_r(NULL, ",", &save)) {
      char *eq = strchr(tok, '=');
      if (!eq) { fprintf(stderr, "harness: GENLIST entry %s is not label=lib.so\n", tok); return 2; }
      *eq = 0;
      lib_label[nlib] = tok;
      lib[nlib++] = must_dlopen(eq + 1);
    }
    if (!nlib) { fprintf(stderr, "harness: empty GENLIST\n"); return 2; }
    snprintf(ref_name, sizeof ref_name, "gen_%s", lib_label[0]);
  }
  pin = must_dlopen(argv[8]);
  pctx = ((pinb_create_fn)sym(pin, "", "pinb_create"))(argv[9], argv[10], argv[11], argv[12], argv[13], argv[14],
                                                       states + 7, states + 10, (int)states[6], (int)states[20],
                                                       (int)states[21]);
  if (!pctx) return 2;
  snprintf(pfx, sizeof pfx, "%s_", prefix);
  memset(C, 0, sizeof C);
  for (k = 0; k < nlib; ++k) {
    const char *opt = lib_label[k];
    char *names = malloc(256), steps[256], *tok, *save = NULL;
    int timed_steps = 0;
    snprintf(steps, sizeof steps, "%s", argv[7]);
    for (tok = strtok_r(steps, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) timed_steps |= !strcmp(tok, opt);
    snprintf(names, 64, "gen_%s", opt);
    snprintf(names + 64, 64, "gen_%s", opt);
    snprintf(names + 128, 64, "gen_%s_step", opt);
    snprintf(names + 192, 64, "gen_%s_step", opt);
    C[nc++] = (cand){.name = names, .group = "hic_law", .ref = ref_name, .kind = LAW_C, .hic = 1,
                     .cf = (casadi_fn)sym(lib[k], pfx, "hic_tau")};
    C[nc++] = (cand){.name = names + 64, .group = "approach_law", .ref = ref_name, .kind = LAW_C, .hic = 0,
                     .cf = (casadi_fn)sym(lib[k], pfx, "approach_tau")};
    for (i = 0; i < 2 && timed_steps; ++i) {
      void *ctl = aligned_alloc(64, (((sizeof_fn)sym(lib[k], pfx, "sizeof_controller"))() + 63) / 64 * 64);
      void *par = malloc(((sizeof_fn)sym(lib[k], pfx, "sizeof_params"))());
      unsigned st;
      ((default_params_fn)sym(lib[k], pfx, "default_params"))(par);
      st = ((init_fn)sym(lib[k], pfx, "init"))(ctl, par, NULL);
      if (i == 1) st |= ((approach_start_fn)sym(lib[k], pfx, "approach_start"))(ctl, rt_path, rt_path + (K_RT / 2) * RT_LEN, 1e4);
      if (st) { fprintf(stderr, "harness: runtime init/approach_start status 0x%x\n", st); return 2; }
      C[nc++] = (cand){.name = names + 128 + 64 * i, .group = i == 0 ? "hic_step" : "approach_step",
                       .ref = "", .kind = i == 0 ? STEP_HIC : STEP_APP, .hic = 0, .ctx = ctl,
                       .step_hic = (step_hic_fn)sym(lib[k], pfx, "step_hic"),
                       .step_app = (step_approach_fn)sym(lib[k], pfx, "step_approach")};
    }
  }
  C[nc++] = (cand){.name = "pin_best", .group = "hic_law", .ref = ref_name, .kind = LAW_PIN, .hic = 1,
                   .pf = (pinb_fn)sym(pin, "", "pinb_hic_best"), .ctx = pctx};
  C[nc++] = (cand){.name = "pin_delassus", .group = "hic_law", .ref = ref_name, .kind = LAW_PIN, .hic = 1,
                   .pf = (pinb_fn)sym(pin, "", "pinb_hic_delassus"), .ctx = pctx};
  C[nc++] = (cand){.name = "pin_literal", .group = "hic_law", .ref = ref_name, .kind = LAW_PIN, .hic = 1,
                   .pf = (pinb_fn)sym(pin, "", "pinb_hic_literal"), .ctx = pctx};
  C[nc++] = (cand){.name = "pin_rnea", .group = "approach_law", .ref = ref_name, .kind = LAW_PIN, .hic = 0,
                   .pf = (pinb_fn)sym(pin, "", "pinb_approach_rnea"), .ctx = pctx};
  C[nc++] = (cand){.name = "pin_crba", .group = "approach_law", .ref = ref_name, .kind = LAW_PIN, .hic = 0,
                   .pf = (pinb_fn)sym(pin, "", "pinb_approach_crba"), .ctx = pctx};
  for (k = 0; k < nc; ++k) {
    C[k].out = calloc((size_t)K * (size_t)(C[k].hic ? HIC_OUT_LEN : NJ), sizeof(double));
    C[k].ns = calloc((size_t)B, sizeof(double));
    C[k].tau_dev = calloc((size_t)K, sizeof(double));
  }

  if (argc == 17) { /* profile one candidate (callgrind) */
    for (k = 0; k < nc && strcmp(C[k].name, argv[15]); ++k) {}
    if (k == nc) { fprintf(stderr, "harness: no candidate %s\n", argv[15]); return 2; }
    run(&C[k], 0, atol(argv[16]));
    printf("%g\n", C[k].out[0]);
    return 0;
  }

  /* ---- 1. check every law candidate against the generated -O2 law, on every state */
  for (k = 0; k < nc; ++k) run(&C[k], 0, K);
  for (k = 0; k < nc; ++k) {
    int r;
    if (!*C[k].ref) continue;
    for (r = 0; r < nc && !(strcmp(C[r].name, C[k].ref) == 0 && C[r].hic == C[k].hic); ++r) {}
    deviations(&C[k], &C[r]);
  }

  /* ---- 2. time, interleaved: round b runs candidate (b + k) % nc in slot k */
  for (k = 0; k < nc; ++k) run(&C[k], 0, N); /* warm-up */
  for (b = 0; b < B; ++b) {
    for (k = 0; k < nc; ++k) {
      cand *c = &C[(b + k) % nc];
      const double t0 = now_ns();
      run(c, (long)b * N, N);
      c->ns[b] = (now_ns() - t0) / (double)N;
    }
  }

  /* ---- report */
  f = fopen(argv[2], "w");
  if (!f) { perror(argv[2]); return 2; }
  fprintf(f, "{\n  \"states\": %d, \"runtime_path_samples\": %d, \"batches\": %ld, \"calls_per_batch\": %ld,\n"
             "  \"candidates\": [\n", K, K_RT, B, N);
  for (k = 0; k < nc; ++k) {
    cand *c = &C[k];
    int o;
    fprintf(f, "    {\"name\": \"%s\", \"group\": \"%s\"", c->name, c->group);
    if (c->kind == STEP_HIC || c->kind == STEP_APP) fprintf(f, ", \"status_or\": %u", c->status_or);
    if (*c->ref) {
      fprintf(f, ", \"checked_against\": \"%s\", \"max_rel_dev\": {", c->ref);
      for (o = 0; o < (c->hic ? N_HIC_OUT : 1); ++o)
        fprintf(f, "%s\"%s\": %.3e", o ? ", " : "", hic_out_name[o], c->dev_max[o]);
      fprintf(f, "}, \"tau_rel_dev_per_state\": [");
      for (i = 0; i < K; ++i) fprintf(f, "%s%.3e", i ? ", " : "", c->tau_dev[i]);
      fprintf(f, "]");
    }
    fprintf(f, ", \"ns_per_call\": [");
    for (b = 0; b < B; ++b) fprintf(f, "%s%.3f", b ? ", " : "", c->ns[b]);
    fprintf(f, "]}%s\n", k + 1 < nc ? "," : "");
  }
  fprintf(f, "  ]\n}\n");
  fclose(f);
  return 0;
}
