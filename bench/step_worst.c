/* bench/step_worst.c -- the runtime's <prefix>_step_hic over adversarial input sequences, interleaved.
 *
 * usage: step_worst OUT.json BATCHES CALLS SINGLE THETA  NAME LIB PREFIX SEQ.f64 K PRE  [NAME LIB PREFIX SEQ K PRE ...]
 *
 * Each group NAME is one controller of library LIB (symbols PREFIX_*), initialised with the library's
 * default parameters (the config's) and theta_ft = THETA (10 comma-separated numbers: a calibrated
 * payload, so the contact reflexes are on), fed the K samples of SEQ (float64 rows: q (n), w_meas (6),
 * the HIC reference (24)) cyclically: PRE untimed steps first (a lead-in: the observer's state, a long
 * rest), then BATCHES rounds in which every group runs CALLS steps, the group order rotating from round
 * to round (timed per batch with clock_gettime), then SINGLE steps of each group timed one by one
 * (percentiles). Writes per group: the per-batch ns per step, the single-step percentiles, the OR of
 * the status words of every step (lead-in included), and the diagnostics' latched faults and reaction
 * at the end. Used by
 * bench/step_worst.py (issue 11: worst case within 1.5x of the median for any input).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define ROW_EXTRA (6 + 24)
#define MAXN 16

typedef size_t (*size_fn)(void);
typedef void (*default_params_fn)(void *);
typedef const char *(*param_info_fn)(int, size_t *, int *, const double **, const double **);
typedef int (*count_fn)(void);
typedef uint32_t (*init_fn)(void *, const void *, const double *);
typedef uint32_t (*step_hic_fn)(void *, const double *, const double *, const void *, double *);
typedef void (*diag_fn)(const void *, void *);

typedef struct {
  const char *name;
  void *ctl;
  step_hic_fn step;
  diag_fn diag;
  int n, K;
  long cursor;
  double *seq, *ns, tau[MAXN], single[7];
  uint32_t status_or;
} group;

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void *need(void *h, const char *prefix, const char *name) {
  char buf[256];
  void *p;
  snprintf(buf, sizeof buf, "%s_%s", prefix, name);
  p = dlsym(h, buf);
  if (!p) { fprintf(stderr, "step_worst: missing symbol %s\n", buf); exit(2); }
  return p;
}

static void step(group *g) {
  const double *r = g->seq + (size_t)(g->cursor % g->K) * (size_t)(g->n + ROW_EXTRA);
  g->status_or |= g->step(g->ctl, r, r + g->n, r + g->n + 6, g->tau);
  g->cursor++;
}

static int cmp(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  int ng = (argc - 6) / 6, i, b, k;
  long B, N, S;
  double theta[10];
  group *G;
  FILE *f;
  if (argc < 12 || (argc - 6) % 6) {
    fprintf(stderr, "usage: %s OUT.json BATCHES CALLS SINGLE THETA NAME LIB PREFIX SEQ K PRE [...]\n", argv[0]);
    return 2;
  }
  B = atol(argv[2]);
  N = atol(argv[3]);
  S = atol(argv[4]);
  {
    char *t = strdup(argv[5]), *tok, *save = NULL;
    for (i = 0, tok = strtok_r(t, ",", &save); tok && i < 10; tok = strtok_r(NULL, ",", &save)) theta[i++] = atof(tok);
    if (i != 10) { fprintf(stderr, "step_worst: THETA needs 10 numbers\n"); return 2; }
  }
  G = calloc((size_t)ng, sizeof *G);
  for (k = 0; k < ng; ++k) {
    char **a = argv + 6 + 6 * k;
    group *g = &G[k];
    void *h = dlopen(a[1], RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    void *par;
    long total, pre = atol(a[5]);
    int np, found = 0;
    if (!h) { fprintf(stderr, "step_worst: %s\n", dlerror()); return 2; }
    g->name = a[0];
    g->K = atoi(a[4]);
    par = calloc(1, ((size_fn)need(h, a[2], "sizeof_params"))());
    ((default_params_fn)need(h, a[2], "default_params"))(par);
    np = ((count_fn)need(h, a[2], "param_count"))();
    for (i = 0; i < np; ++i) { /* theta_ft by name: no struct layout assumed */
      size_t off;
      int size;
      const double *lo, *hi;
      const char *pname = ((param_info_fn)need(h, a[2], "param_info"))(i, &off, &size, &lo, &hi);
      if (pname && !strcmp(pname, "theta_ft") && size == 10) {
        memcpy((double *)par + off, theta, sizeof theta);
        found = 1;
      }
    }
    if (!found) { fprintf(stderr, "step_worst: %s has no theta_ft parameter\n", a[1]); return 2; }
    g->ctl = aligned_alloc(64, (((size_fn)need(h, a[2], "sizeof_controller"))() + 63) / 64 * 64);
    if (((init_fn)need(h, a[2], "init"))(g->ctl, par, NULL)) { fprintf(stderr, "step_worst: init refused\n"); return 2; }
    g->step = (step_hic_fn)need(h, a[2], "step_hic");
    g->diag = (diag_fn)need(h, a[2], "get_diagnostics");
    f = fopen(a[3], "rb");
    if (!f) { perror(a[3]); return 2; }
    fseek(f, 0, SEEK_END);
    total = ftell(f) / (long)sizeof(double);
    fseek(f, 0, SEEK_SET);
    g->n = (int)(total / g->K) - ROW_EXTRA;
    if (g->K <= 0 || total % g->K || g->n < 1 || g->n > MAXN) {
      fprintf(stderr, "step_worst: %s: %ld values do not make %d rows\n", a[3], total, g->K);
      return 2;
    }
    g->seq = malloc((size_t)total * sizeof(double));
    if (fread(g->seq, sizeof(double), (size_t)total, f) != (size_t)total) { perror(a[3]); return 2; }
    fclose(f);
    g->ns = calloc((size_t)B, sizeof(double));
    for (i = 0; i < pre; ++i) step(g); /* lead-in, untimed */
  }
  for (k = 0; k < ng; ++k) /* warm-up of the timed section */
    for (i = 0; i < N; ++i) step(&G[k]);
  for (b = 0; b < B; ++b)
    for (i = 0; i < ng; ++i) {
      group *g = &G[(b + i) % ng];
      const double t0 = now_ns();
      for (k = 0; k < N; ++k) step(g);
      g->ns[b] = (now_ns() - t0) / (double)N;
    }
  {
    double *one = malloc((size_t)(S > 0 ? S : 1) * sizeof(double));
    static const double pct[6] = {50, 90, 99, 99.9, 0, 100};
    for (k = 0; k < ng; ++k) {
      group *g = &G[k];
      for (i = 0; i < S; ++i) {
        const double t0 = now_ns();
        step(g);
        one[i] = now_ns() - t0;
      }
      qsort(one, (size_t)S, sizeof(double), cmp);
      for (i = 0; i < 6; ++i) g->single[i] = S ? one[(long)(pct[i] / 100.0 * (double)(S - 1) + 0.5)] : 0.0;
      g->single[4] = S ? one[0] : 0.0; /* min */
    }
  }
  f = fopen(argv[1], "w");
  if (!f) { perror(argv[1]); return 2; }
  fprintf(f, "{\n");
  for (k = 0; k < ng; ++k) {
    group *g = &G[k];
    uint32_t diag[1024];
    g->diag(g->ctl, diag); /* uint32 status, latched, reaction, ... (run.py checks the layout) */
    fprintf(f, "  \"%s\": {\"status_or\": %u, \"latched\": %u, \"reaction\": %u, \"single_step_ns\": {\"p50\": %.1f, \"p90\": %.1f, "
               "\"p99\": %.1f, \"p99.9\": %.1f, \"min\": %.1f, \"max\": %.1f, \"steps\": %ld}, \"ns_per_call\": [",
            g->name, g->status_or, diag[1], diag[2], g->single[0], g->single[1], g->single[2], g->single[3], g->single[4],
            g->single[5], S);
    for (b = 0; b < B; ++b) fprintf(f, "%s%.3f", b ? ", " : "", g->ns[b]);
    fprintf(f, "]}%s\n", k + 1 < ng ? "," : "");
  }
  fprintf(f, "}\n");
  fclose(f);
  return 0;
}
