/*
 * rt_stats.h - timing statistics of the cycle without allocation: a
 * histogram of 1 us bins up to RT_STATS_BINS us (longer values land in the
 * last bin and in max), from which the percentiles are read.
 */
#ifndef SVSDP_RT_STATS_H
#define SVSDP_RT_STATS_H

#include <stdatomic.h>
#include <stdint.h>

#define RT_STATS_BINS 20000 /* 20 ms of 1 us bins */

/* Written by the cycle, read by the monitor thread: relaxed atomics (each
 * counter is exact; a reader may see a sample in count but not yet in a bin). */
typedef struct {
    _Atomic uint32_t bins[RT_STATS_BINS];
    _Atomic uint64_t count;
    _Atomic int64_t max_ns;
} rt_histogram_t;

void rt_histogram_reset(rt_histogram_t *h);
/* O(1): count one sample (negative values count as 0). */
void rt_histogram_add(rt_histogram_t *h, int64_t ns);
/* The q-quantile (0 < q <= 1) in seconds, to the bin (1 us); 0 when empty.
 * O(bins): not for the cycle. */
double rt_histogram_quantile_s(const rt_histogram_t *h, double q);

#endif
