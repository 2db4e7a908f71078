/* stats.c -- see stats.h. */
#define _POSIX_C_SOURCE 199309L
#include "stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int64_t now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double quantile(const double *v, size_t n, double p) {
  double *s, r;
  size_t k;
  if (n == 0 || !(s = malloc(n * sizeof *s))) return NAN;
  memcpy(s, v, n * sizeof *s);
  qsort(s, n, sizeof *s, cmp_double);
  k = (size_t)ceil(p * (double)n); /* nearest rank: the smallest value with at least p n values at or below it */
  r = s[k == 0 ? 0 : (k > n ? n - 1 : k - 1)];
  free(s);
  return r;
}

double max_of(const double *v, size_t n) {
  double m = -HUGE_VAL;
  size_t i;
  for (i = 0; i < n; ++i)
    if (v[i] > m) m = v[i];
  return m;
}

double min_of(const double *v, size_t n) {
  double m = HUGE_VAL;
  size_t i;
  for (i = 0; i < n; ++i)
    if (v[i] < m) m = v[i];
  return m;
}
