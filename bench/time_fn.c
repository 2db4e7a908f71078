/* bench/time_fn.c -- per-call time of casadi-generated functions on sets of input states, interleaved.
 *
 * usage: time_fn OUT.json BATCHES CALLS  NAME LIB FN STATES K  [NAME LIB FN STATES K ...]
 *
 * Each group NAME runs function FN of library LIB (a casadi-generated C function: FN, FN_n_in,
 * FN_sparsity_in, FN_work) on the K input sets of STATES (float64, each set = every input's nonzeros
 * in order, as sized by FN_sparsity_in). One round = one batch of CALLS calls of every group (the
 * groups rotating through their sets), the group order rotating from round to round; BATCHES rounds.
 * Writes per-batch ns per call of every group, and the first output's first value for each set (a
 * check that the group ran what it was given). Used by bench/run.py for the law's worst case over
 * adversarial inputs and for the multi-rate split.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef int (*casadi_fn)(const double **, double **, long long *, double *, int);
typedef long long (*n_io_fn)(void);
typedef const long long *(*sparsity_fn)(long long);
typedef int (*work_fn)(long long *, long long *, long long *, long long *);

typedef struct {
  const char *name;
  casadi_fn f;
  int K, n_in, n_out;
  const double ***arg; /* K x n_in */
  double **res, *out;
  long long *iw;
  double *w, *ns, first;
} group;

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void *need(void *h, const char *fn, const char *suffix) {
  char buf[256];
  void *p;
  snprintf(buf, sizeof buf, "%s%s", fn, suffix);
  p = dlsym(h, buf);
  if (!p) { fprintf(stderr, "time_fn: missing symbol %s\n", buf); exit(2); }
  return p;
}

/* casadi's compressed column storage: nrow, ncol, colind[ncol + 1], row[nnz]; or nrow, ncol, 1 for a
 * dense matrix (colind[0] is 0 otherwise) */
static long long nnz(const long long *sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }

int main(int argc, char **argv) {
  int ng = (argc - 4) / 5, g, b, k, i;
  long B, N;
  group *G;
  FILE *f;
  if (argc < 9 || (argc - 4) % 5) {
    fprintf(stderr, "usage: %s OUT.json BATCHES CALLS NAME LIB FN STATES K [NAME LIB FN STATES K ...]\n", argv[0]);
    return 2;
  }
  B = atol(argv[2]);
  N = atol(argv[3]);
  G = calloc((size_t)ng, sizeof *G);
  for (g = 0; g < ng; ++g) {
    char **a = argv + 4 + 5 * g;
    void *h = dlopen(a[1], RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    long long sz_arg, sz_res, sz_iw, sz_w, len = 0, total;
    double *states;
    group *c = &G[g];
    if (!h) { fprintf(stderr, "time_fn: %s\n", dlerror()); return 2; }
    c->name = a[0];
    c->f = (casadi_fn)need(h, a[2], "");
    c->n_in = (int)((n_io_fn)need(h, a[2], "_n_in"))();
    c->n_out = (int)((n_io_fn)need(h, a[2], "_n_out"))();
    ((work_fn)need(h, a[2], "_work"))(&sz_arg, &sz_res, &sz_iw, &sz_w);
    c->K = atoi(a[4]);
    for (i = 0; i < c->n_in; ++i) len += nnz(((sparsity_fn)need(h, a[2], "_sparsity_in"))(i));
    f = fopen(a[3], "rb");
    if (!f) { perror(a[3]); return 2; }
    fseek(f, 0, SEEK_END);
    total = ftell(f) / (long)sizeof(double);
    fseek(f, 0, SEEK_SET);
    if (total != len * c->K) {
      fprintf(stderr, "time_fn: %s has %lld values, %s needs %d x %lld\n", a[3], total, a[2], c->K, len);
      return 2;
    }
    states = malloc((size_t)total * sizeof(double));
    if (fread(states, sizeof(double), (size_t)total, f) != (size_t)total) { perror(a[3]); return 2; }
    fclose(f);
    c->arg = malloc((size_t)c->K * sizeof *c->arg);
    for (k = 0; k < c->K; ++k) {
      long long off = k * len;
      c->arg[k] = malloc((size_t)(sz_arg > c->n_in ? sz_arg : c->n_in) * sizeof(double *));
      for (i = 0; i < c->n_in; ++i) {
        c->arg[k][i] = states + off;
        off += nnz(((sparsity_fn)need(h, a[2], "_sparsity_in"))(i));
      }
    }
    c->res = malloc((size_t)(sz_res > c->n_out ? sz_res : c->n_out) * sizeof(double *));
    {
      long long out_len = 0;
      for (i = 0; i < c->n_out; ++i) out_len += nnz(((sparsity_fn)need(h, a[2], "_sparsity_out"))(i));
      c->out = calloc((size_t)out_len, sizeof(double));
      for (i = 0, out_len = 0; i < c->n_out; ++i) {
        c->res[i] = c->out + out_len;
        out_len += nnz(((sparsity_fn)need(h, a[2], "_sparsity_out"))(i));
      }
    }
    c->iw = calloc((size_t)(sz_iw + 1), sizeof(long long));
    c->w = calloc((size_t)(sz_w + 1), sizeof(double));
    c->ns = calloc((size_t)B, sizeof(double));
    c->f(c->arg[0], c->res, c->iw, c->w, 0);
    c->first = c->out[0];
  }
  for (g = 0; g < ng; ++g) /* warm-up */
    for (k = 0; k < N; ++k) G[g].f(G[g].arg[k % G[g].K], G[g].res, G[g].iw, G[g].w, 0);
  for (b = 0; b < B; ++b)
    for (i = 0; i < ng; ++i) {
      group *c = &G[(b + i) % ng];
      const double t0 = now_ns();
      for (k = 0; k < N; ++k) c->f(c->arg[(b * N + k) % c->K], c->res, c->iw, c->w, 0);
      c->ns[b] = (now_ns() - t0) / (double)N;
    }
  f = fopen(argv[1], "w");
  if (!f) { perror(argv[1]); return 2; }
  fprintf(f, "{\n");
  for (g = 0; g < ng; ++g) {
    fprintf(f, "  \"%s\": {\"states\": %d, \"first_output_of_state_0\": ", G[g].name, G[g].K);
    if (isfinite(G[g].first)) fprintf(f, "%.17g", G[g].first);
    else fprintf(f, "\"%g\"", G[g].first); /* nan / inf: not JSON numbers */
    fprintf(f, ", \"ns_per_call\": [");
    for (b = 0; b < B; ++b) fprintf(f, "%s%.3f", b ? ", " : "", G[g].ns[b]);
    fprintf(f, "]}%s\n", g + 1 < ng ? "," : "");
  }
  fprintf(f, "}\n");
  fclose(f);
  return 0;
}
