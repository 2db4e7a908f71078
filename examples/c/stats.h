/* stats.h -- a monotonic clock and order statistics for the report (step-time percentiles, force errors). */
#ifndef STATS_H
#define STATS_H

#include <stddef.h>
#include <stdint.h>

/* nanoseconds of CLOCK_MONOTONIC */
int64_t now_ns(void);
/* the p-quantile (0 <= p <= 1) of v[0..n-1], nearest rank on a sorted copy; v is not changed (NAN for n = 0) */
double quantile(const double *v, size_t n, double p);
double max_of(const double *v, size_t n);
double min_of(const double *v, size_t n);

#endif
