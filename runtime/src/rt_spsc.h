/*
 * rt_spsc.h - a lock-free single-producer/single-consumer ring buffer (C11
 * <stdatomic.h>), one typed queue per RT_SPSC_DEFINE:
 *
 *     RT_SPSC_DEFINE(cmdq, rt_command_t, 64)
 *
 * defines the type cmdq_t (storage inside the struct, no allocation) and
 *
 *     void   cmdq_init(cmdq_t *q);                         before any use, not concurrent
 *     int    cmdq_push(cmdq_t *q, const rt_command_t *v);  producer: 0, or -1 when full
 *     int    cmdq_pop(cmdq_t *q, rt_command_t *out);       consumer: 1 when one was taken, else 0
 *     size_t cmdq_space(cmdq_t *q);                        producer: free slots (a lower bound)
 *     size_t cmdq_count(cmdq_t *q);                        consumer: queued items (a lower bound)
 *     size_t cmdq_capacity(void);
 *
 * Exactly one thread may push and exactly one (other or the same) thread may
 * pop. Nothing blocks, nothing allocates, nothing takes a lock: the producer
 * owns `head`, the consumer owns `tail`; each publishes its index with a
 * release store and reads the other's with an acquire load, so an element's
 * bytes are written before the consumer can see it and read before the
 * producer can reuse its slot. Each side also keeps a private copy of the
 * other side's index and only reloads it (one cache-line transfer) when the
 * queue looks full (producer) or empty (consumer).
 *
 * The indices run freely (size_t, wrapping modulo 2^N); the capacity is a
 * power of two, so `index & (capacity - 1)` is the slot and `head - tail` is
 * the fill level even across the wrap. The full capacity is usable.
 */
#ifndef SVSDP_RT_SPSC_H
#define SVSDP_RT_SPSC_H

#include <stdalign.h>
#include <stdatomic.h>
#include <stddef.h>

#if ATOMIC_POINTER_LOCK_FREE != 2
#error "rt_spsc.h needs always lock-free pointer-sized atomics"
#endif

/* Keeps the producer's and the consumer's indices off each other's cache line. */
#define RT_SPSC_CACHE_LINE 64

#define RT_SPSC_DEFINE(NAME, TYPE, CAPACITY)                                                       \
    _Static_assert((CAPACITY) >= 2 && ((CAPACITY) & ((CAPACITY) - 1)) == 0,                        \
                   #NAME ": the capacity must be a power of two, at least 2");                     \
    typedef struct {                                                                               \
        alignas(RT_SPSC_CACHE_LINE) atomic_size_t head; /* next slot to write (producer) */       \
        size_t tail_cache;                               /* producer's view of tail */            \
        alignas(RT_SPSC_CACHE_LINE) atomic_size_t tail; /* next slot to read (consumer) */        \
        size_t head_cache;                               /* consumer's view of head */            \
        alignas(RT_SPSC_CACHE_LINE) TYPE slots[(CAPACITY)];                                        \
    } NAME##_t;                                                                                    \
                                                                                                   \
    static inline size_t NAME##_capacity(void) { return (size_t)(CAPACITY); }                      \
                                                                                                   \
    static inline void NAME##_init(NAME##_t *q)                                                    \
    {                                                                                              \
        atomic_init(&q->head, (size_t)0);                                                          \
        atomic_init(&q->tail, (size_t)0);                                                          \
        q->tail_cache = 0;                                                                         \
        q->head_cache = 0;                                                                         \
    }                                                                                              \
                                                                                                   \
    static inline int NAME##_push(NAME##_t *q, const TYPE *v)                                      \
    {                                                                                              \
        const size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);                     \
        if (h - q->tail_cache >= (size_t)(CAPACITY)) {                                             \
            q->tail_cache = atomic_load_explicit(&q->tail, memory_order_acquire);                  \
            if (h - q->tail_cache >= (size_t)(CAPACITY)) {                                         \
                return -1;                                                                         \
            }                                                                                      \
        }                                                                                          \
        q->slots[h & ((size_t)(CAPACITY) - 1u)] = *v;                                              \
        atomic_store_explicit(&q->head, h + 1u, memory_order_release);                             \
        return 0;                                                                                  \
    }                                                                                              \
                                                                                                   \
    static inline int NAME##_pop(NAME##_t *q, TYPE *out)                                           \
    {                                                                                              \
        const size_t t = atomic_load_explicit(&q->tail, memory_order_relaxed);                     \
        if (t == q->head_cache) {                                                                  \
            q->head_cache = atomic_load_explicit(&q->head, memory_order_acquire);                  \
            if (t == q->head_cache) {                                                              \
                return 0;                                                                          \
            }                                                                                      \
        }                                                                                          \
        *out = q->slots[t & ((size_t)(CAPACITY) - 1u)];                                            \
        atomic_store_explicit(&q->tail, t + 1u, memory_order_release);                             \
        return 1;                                                                                  \
    }                                                                                              \
                                                                                                   \
    static inline size_t NAME##_space(NAME##_t *q)                                                 \
    {                                                                                              \
        const size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);                     \
        q->tail_cache = atomic_load_explicit(&q->tail, memory_order_acquire);                      \
        return (size_t)(CAPACITY) - (h - q->tail_cache);                                           \
    }                                                                                              \
                                                                                                   \
    static inline size_t NAME##_count(NAME##_t *q)                                                 \
    {                                                                                              \
        const size_t t = atomic_load_explicit(&q->tail, memory_order_relaxed);                     \
        q->head_cache = atomic_load_explicit(&q->head, memory_order_acquire);                      \
        return q->head_cache - t;                                                                  \
    }                                                                                              \
    typedef int NAME##_require_semicolon_

#endif
