/* Timing histogram (rt_stats.h). */
#include "rt_stats.h"

void rt_histogram_reset(rt_histogram_t *h) {
    for (int i = 0; i < RT_STATS_BINS; ++i) {
        atomic_init(&h->bins[i], 0u);
    }
    atomic_init(&h->count, 0u);
    atomic_init(&h->max_ns, 0);
}

void rt_histogram_add(rt_histogram_t *h, int64_t ns) {
    if (ns < 0) {
        ns = 0;
    }
    int64_t bin = ns / 1000;
    if (bin >= RT_STATS_BINS) {
        bin = RT_STATS_BINS - 1;
    }
    atomic_fetch_add_explicit(&h->bins[bin], 1u, memory_order_relaxed);
    atomic_fetch_add_explicit(&h->count, 1u, memory_order_relaxed);
    if (ns > atomic_load_explicit(&h->max_ns, memory_order_relaxed)) {
        atomic_store_explicit(&h->max_ns, ns, memory_order_relaxed); /* one writer: no CAS needed */
    }
}

double rt_histogram_quantile_s(const rt_histogram_t *h, double q) {
    uint64_t total = 0;
    for (int i = 0; i < RT_STATS_BINS; ++i) {
        total += atomic_load_explicit(&h->bins[i], memory_order_relaxed);
    }
    const double max_s = (double)atomic_load_explicit(&h->max_ns, memory_order_relaxed) * 1e-9;
    if (total == 0) {
        return 0.0;
    }
    const double rank = q * (double)total;
    uint64_t seen = 0;
    for (int i = 0; i < RT_STATS_BINS; ++i) {
        seen += atomic_load_explicit(&h->bins[i], memory_order_relaxed);
        if ((double)seen >= rank) {
            /* the upper edge of the bin, capped by the true maximum */
            const double edge = (double)(i + 1) * 1e-6;
            return edge < max_s ? edge : max_s;
        }
    }
    return max_s;
}
