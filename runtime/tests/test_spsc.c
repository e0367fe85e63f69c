/*
 * test_spsc.c - unit tests of rt_spsc.h (cmocka): the single-threaded
 * contract (empty, full, FIFO order, index wrap-around) and millions of items
 * through a producer and a consumer thread (order, no loss, no duplicates, no
 * torn elements), with small and large capacities.
 *
 * gcc -std=c11 -O2 -g -Wall -Wextra -Werror -pedantic -Wshadow -D_GNU_SOURCE -Iruntime/src \
 *     runtime/tests/test_spsc.c -lcmocka -lpthread -o build/tests/test_spsc
 * (add -fsanitize=thread for ThreadSanitizer)
 */
#include <pthread.h>
#include <sched.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "rt_spsc.h"

/* An element wider than a machine word: all words carry the sequence number,
 * so a slot read before it was completely written shows up as a mismatch. */
typedef struct {
    uint64_t w[8];
} wide_t;

RT_SPSC_DEFINE(q8, uint64_t, 8);
RT_SPSC_DEFINE(q2, uint64_t, 2);
RT_SPSC_DEFINE(q1024, uint64_t, 1024);
RT_SPSC_DEFINE(qwide, wide_t, 16);

static q8_t g_q8;
static q2_t g_q2;
static q1024_t g_q1024;
static qwide_t g_qwide;

/* ---- single thread ---------------------------------------------------- */

static void test_empty_pop_fails(void **state) {
    (void)state;
    q8_init(&g_q8);
    uint64_t v = 12345;
    assert_int_equal(q8_pop(&g_q8, &v), 0);
    assert_int_equal(v, 12345); /* untouched */
    assert_int_equal(q8_count(&g_q8), 0);
    assert_int_equal(q8_space(&g_q8), 8);
    assert_int_equal(q8_capacity(), 8);
}

static void test_full_push_fails_and_order(void **state) {
    (void)state;
    q8_init(&g_q8);
    for (uint64_t i = 0; i < 8; i++) {
        assert_int_equal(q8_push(&g_q8, &i), 0);
    }
    const uint64_t extra = 99;
    assert_int_equal(q8_push(&g_q8, &extra), -1);
    assert_int_equal(q8_space(&g_q8), 0);
    assert_int_equal(q8_count(&g_q8), 8);
    uint64_t v;
    for (uint64_t i = 0; i < 8; i++) {
        assert_int_equal(q8_pop(&g_q8, &v), 1);
        assert_int_equal(v, i);
    }
    assert_int_equal(q8_pop(&g_q8, &v), 0);
    /* one slot freed is one push possible again */
    assert_int_equal(q8_push(&g_q8, &extra), 0);
    assert_int_equal(q8_pop(&g_q8, &v), 1);
    assert_int_equal(v, 99);
}

static void test_interleaved_fifo(void **state) {
    (void)state;
    q8_init(&g_q8);
    uint64_t next_in = 0, next_out = 0, v;
    /* batches of 1..8 pushes and 1..8 pops, many times round the ring */
    for (int round = 0; round < 10000; round++) {
        const int n_push = 1 + round % 8;
        for (int i = 0; i < n_push; i++) {
            if (q8_push(&g_q8, &next_in) == 0) {
                next_in++;
            } else {
                assert_int_equal(next_in - next_out, 8); /* only fails when full */
            }
        }
        const int n_pop = 1 + (round * 5) % 8;
        for (int i = 0; i < n_pop; i++) {
            if (q8_pop(&g_q8, &v)) {
                assert_int_equal(v, next_out);
                next_out++;
            } else {
                assert_int_equal(next_in, next_out); /* only fails when empty */
            }
        }
    }
    while (q8_pop(&g_q8, &v)) {
        assert_int_equal(v, next_out);
        next_out++;
    }
    assert_int_equal(next_in, next_out);
}

static void test_index_wraparound(void **state) {
    (void)state;
    /* start the free-running indices just below SIZE_MAX */
    q8_init(&g_q8);
    const size_t start = SIZE_MAX - 5;
    atomic_store(&g_q8.head, start);
    atomic_store(&g_q8.tail, start);
    g_q8.head_cache = start;
    g_q8.tail_cache = start;
    uint64_t v = 0;
    for (uint64_t i = 0; i < 8; i++) {
        assert_int_equal(q8_push(&g_q8, &i), 0);
    }
    assert_int_equal(q8_push(&g_q8, &v), -1);
    assert_int_equal(q8_count(&g_q8), 8);
    for (uint64_t i = 0; i < 8; i++) {
        assert_int_equal(q8_pop(&g_q8, &v), 1);
        assert_int_equal(v, i);
    }
    assert_int_equal(q8_pop(&g_q8, &v), 0);
    assert_true(atomic_load(&g_q8.head) < start); /* wrapped */
    for (uint64_t i = 0; i < 100; i++) {
        assert_int_equal(q8_push(&g_q8, &i), 0);
        assert_int_equal(q8_pop(&g_q8, &v), 1);
        assert_int_equal(v, i);
    }
}

/* ---- two threads ------------------------------------------------------ */

typedef struct {
    void *q;
    uint64_t n;
    uint64_t full_hits;
} producer_arg_t;

#define PRODUCER(NAME, TYPE, FILL)                                      \
    static void *NAME##_producer(void *p) {                             \
        producer_arg_t *a = p;                                          \
        NAME##_t *q = a->q;                                             \
        for (uint64_t i = 0; i < a->n; i++) {                           \
            TYPE v;                                                     \
            FILL;                                                       \
            while (NAME##_push(q, &v) != 0) {                           \
                a->full_hits++;                                         \
                sched_yield();                                          \
            }                                                           \
        }                                                               \
        return NULL;                                                    \
    }

PRODUCER(q2, uint64_t, v = i)
PRODUCER(q1024, uint64_t, v = i)
PRODUCER(qwide, wide_t, for (int k = 0; k < 8; k++) v.w[k] = i * 8u + (uint64_t)k)

typedef struct {
    uint64_t received, out_of_order, torn, empty_hits;
} consumer_result_t;

static void run_u64(void *q, void *(*producer)(void *), int (*pop)(void *, uint64_t *), uint64_t n) {
    producer_arg_t a = {q, n, 0};
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, producer, &a), 0);
    consumer_result_t r = {0, 0, 0, 0};
    uint64_t v;
    while (r.received < n) {
        if (pop(q, &v)) {
            r.out_of_order += (v != r.received);
            r.received++;
        } else {
            r.empty_hits++;
            sched_yield();
        }
    }
    assert_int_equal(pthread_join(th, NULL), 0);
    assert_int_equal(r.received, n);
    assert_int_equal(r.out_of_order, 0);
    assert_int_equal(pop(q, &v), 0); /* nothing extra */
    print_message("  %llu items, producer saw full %llu times, consumer saw empty %llu times\n",
                  (unsigned long long)n, (unsigned long long)a.full_hits,
                  (unsigned long long)r.empty_hits);
}

static int pop_q2(void *q, uint64_t *v) { return q2_pop(q, v); }
static int pop_q1024(void *q, uint64_t *v) { return q1024_pop(q, v); }

static void test_threads_capacity_2(void **state) {
    (void)state;
    q2_init(&g_q2);
    run_u64(&g_q2, q2_producer, pop_q2, 1000000u);
}

static void test_threads_capacity_1024(void **state) {
    (void)state;
    q1024_init(&g_q1024);
    run_u64(&g_q1024, q1024_producer, pop_q1024, 10000000u);
}

static void test_threads_wide_elements(void **state) {
    (void)state;
    qwide_init(&g_qwide);
    const uint64_t n = 3000000u;
    producer_arg_t a = {&g_qwide, n, 0};
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, qwide_producer, &a), 0);
    consumer_result_t r = {0, 0, 0, 0};
    wide_t v;
    while (r.received < n) {
        if (qwide_pop(&g_qwide, &v)) {
            r.out_of_order += (v.w[0] != r.received * 8u);
            for (int k = 1; k < 8; k++) {
                r.torn += (v.w[k] != v.w[0] + (uint64_t)k);
            }
            r.received++;
        } else {
            r.empty_hits++;
            sched_yield();
        }
    }
    assert_int_equal(pthread_join(th, NULL), 0);
    assert_int_equal(r.out_of_order, 0);
    assert_int_equal(r.torn, 0);
    assert_int_equal(qwide_pop(&g_qwide, &v), 0);
    print_message("  %llu wide items, producer saw full %llu times, consumer saw empty %llu times\n",
                  (unsigned long long)n, (unsigned long long)a.full_hits,
                  (unsigned long long)r.empty_hits);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_empty_pop_fails),
        cmocka_unit_test(test_full_push_fails_and_order),
        cmocka_unit_test(test_interleaved_fifo),
        cmocka_unit_test(test_index_wraparound),
        cmocka_unit_test(test_threads_capacity_2),
        cmocka_unit_test(test_threads_capacity_1024),
        cmocka_unit_test(test_threads_wide_elements),
    };
    return cmocka_run_group_tests_name("rt_spsc", tests, NULL, NULL);
}
