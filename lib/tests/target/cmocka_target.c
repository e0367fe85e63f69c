/* The cmocka subset of cmocka.h (this directory) for bare-metal targets:
 * output on the semihosting console in cmocka's format, one jmp_buf to end
 * a failing test. */
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "target.h"

enum { RESULT_PASS, RESULT_FAIL, RESULT_SKIP };

static jmp_buf test_exit;   /* where a failing assertion returns to */
static int test_running;    /* an assertion outside a test ends the program */

/* Debian's newlib for arm-none-eabi has no C99 %z (it prints "zu"); size_t
 * is unsigned int here, so a format's z modifiers are dropped (the tests'
 * messages print size_t with %zu). */
typedef char size_t_is_unsigned_int[sizeof(size_t) == sizeof(unsigned) ? 1 : -1];

static const char *without_z(const char *format, char *buf, size_t n) {
    size_t j = 0;
    for (const char *c = format; *c != '\0'; ++c) {
        if (j + 3 >= n) { /* room for two characters and the end */
            return format; /* too long to rewrite: as it is */
        }
        buf[j++] = *c;
        if (*c == '%' && c[1] == '%') {
            buf[j++] = *++c;
        } else if (*c == '%') {
            while (c[1] != '\0' && strchr("-+ #0123456789.*", c[1]) != NULL && j + 3 < n) {
                buf[j++] = *++c;
            }
            if (c[1] == 'z') {
                ++c;
            }
        }
    }
    buf[j] = '\0';
    return buf;
}

static void vprint(FILE *to, const char *format, va_list ap) {
    char buf[256];
    vfprintf(to, without_z(format, buf, sizeof buf), ap);
}

void print_message(const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    vprint(stdout, format, ap);
    va_end(ap);
}

void print_error(const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    vprint(stderr, format, ap);
    va_end(ap);
}

static void end_test(int result, const char *file, int line) __attribute__((noreturn));
static void end_test(int result, const char *file, int line) {
    if (result == RESULT_FAIL) {
        print_error("[   LINE   ] --- %s:%d: error: Failure!\n", file, line);
    }
    if (!test_running) { /* nothing to return to */
        print_error("[  ERROR   ] an assertion outside a test\n");
        fflush(NULL);
        target_exit(1);
    }
    longjmp(test_exit, result);
}

void _fail(const char *file, int line) {
    end_test(RESULT_FAIL, file, line);
}

void _skip(const char *file, int line) {
    end_test(RESULT_SKIP, file, line);
}

void _assert_true(LargestIntegralType result, const char *expression, const char *file, int line) {
    if (!result) {
        print_error("%s\n", expression);
        _fail(file, line);
    }
}

void _assert_int_equal(LargestIntegralType a, LargestIntegralType b, const char *file, int line) {
    if (a != b) {
        print_error("%lld (%#llx) != %lld (%#llx)\n", (long long)a, (unsigned long long)a,
                    (long long)b, (unsigned long long)b);
        _fail(file, line);
    }
}

void _assert_int_not_equal(LargestIntegralType a, LargestIntegralType b, const char *file, int line) {
    if (a == b) {
        print_error("%lld (%#llx) == %lld\n", (long long)a, (unsigned long long)a, (long long)b);
        _fail(file, line);
    }
}

void _assert_return_code(LargestIntegralType result, size_t rlen, LargestIntegralType error,
                         const char *expression, const char *file, int line) {
    /* negative in the expression's own width */
    const int negative = rlen < sizeof result ? ((result >> (rlen * 8u - 1u)) & 1u) != 0u : (intmax_t)result < 0;
    if (negative) {
        print_error("%s < 0, errno(%lld)\n", expression, (long long)error);
        _fail(file, line);
    }
}

void _assert_float_equal(float a, float b, float epsilon, const char *file, int line) {
    if (!(a == b || fabsf(a - b) <= epsilon)) {
        print_error("%f != %f (epsilon %f)\n", (double)a, (double)b, (double)epsilon);
        _fail(file, line);
    }
}

void _assert_float_not_equal(float a, float b, float epsilon, const char *file, int line) {
    if (a == b || fabsf(a - b) <= epsilon) {
        print_error("%f == %f (epsilon %f)\n", (double)a, (double)b, (double)epsilon);
        _fail(file, line);
    }
}

void _assert_string_equal(const char *a, const char *b, const char *file, int line) {
    if (a == NULL || b == NULL ? a != b : strcmp(a, b) != 0) {
        print_error("\"%s\" != \"%s\"\n", a ? a : "(null)", b ? b : "(null)");
        _fail(file, line);
    }
}

void _assert_string_not_equal(const char *a, const char *b, const char *file, int line) {
    if (a == NULL || b == NULL ? a == b : strcmp(a, b) == 0) {
        print_error("\"%s\" == \"%s\"\n", a ? a : "(null)", b ? b : "(null)");
        _fail(file, line);
    }
}

void _assert_memory_equal(const void *a, const void *b, size_t size, const char *file, int line) {
    const unsigned char *pa = a, *pb = b;
    size_t differ = 0;
    for (size_t i = 0; i < size; ++i) {
        if (pa[i] != pb[i]) {
            if (differ++ < 8u) {
                print_error("difference at offset %u 0x%02x 0x%02x\n", (unsigned)i, pa[i], pb[i]);
            }
        }
    }
    if (differ != 0u) {
        print_error("%u bytes of %p and %p differ\n", (unsigned)differ, a, b);
        _fail(file, line);
    }
}

void _assert_memory_not_equal(const void *a, const void *b, size_t size, const char *file, int line) {
    if (memcmp(a, b, size) == 0) {
        print_error("%u bytes of %p and %p are the same\n", (unsigned)size, a, b);
        _fail(file, line);
    }
}

void _assert_in_range(LargestIntegralType value, LargestIntegralType minimum, LargestIntegralType maximum,
                      const char *file, int line) {
    if (value < minimum || value > maximum) {
        print_error("%llu is not within the range %llu-%llu\n", (unsigned long long)value, (unsigned long long)minimum, (unsigned long long)maximum);
        _fail(file, line);
    }
}

void _assert_not_in_range(LargestIntegralType value, LargestIntegralType minimum, LargestIntegralType maximum,
                          const char *file, int line) {
    if (value >= minimum && value <= maximum) {
        print_error("%llu is within the range %llu-%llu\n", (unsigned long long)value, (unsigned long long)minimum, (unsigned long long)maximum);
        _fail(file, line);
    }
}

static int in_set(LargestIntegralType value, const LargestIntegralType values[], size_t count) {
    for (size_t i = 0; i < count; ++i) {
        if (values[i] == value) {
            return 1;
        }
    }
    return 0;
}

void _assert_in_set(LargestIntegralType value, const LargestIntegralType values[], size_t count,
                    const char *file, int line) {
    if (!in_set(value, values, count)) {
        print_error("%llu is not within the set\n", (unsigned long long)value);
        _fail(file, line);
    }
}

void _assert_not_in_set(LargestIntegralType value, const LargestIntegralType values[], size_t count,
                        const char *file, int line) {
    if (in_set(value, values, count)) {
        print_error("%llu is within the set\n", (unsigned long long)value);
        _fail(file, line);
    }
}

/* Runs fixture or test under the jmp_buf; RESULT_*. volatile: a longjmp
 * comes back into this frame. */
static int run_guarded(CMUnitTestFunction test, CMFixtureFunction fixture, void **state) {
    volatile int result = RESULT_PASS;
    const int jumped = setjmp(test_exit);
    if (jumped != 0) {
        result = jumped;
    } else {
        test_running = 1;
        if (test != NULL) {
            test(state);
        } else if (fixture(state) != 0) {
            print_error("fixture failed\n");
            result = RESULT_FAIL;
        }
    }
    test_running = 0;
    return result;
}

int _cmocka_run_group_tests(const char *group_name, const struct CMUnitTest *tests, size_t count,
                            CMFixtureFunction group_setup, CMFixtureFunction group_teardown) {
    void *group_state = NULL;
    size_t passed = 0, failed = 0, skipped = 0;
    print_message("[==========] %s: Running %u test(s).\n", group_name, (unsigned)count);
    if (group_setup != NULL && run_guarded(NULL, group_setup, &group_state) != RESULT_PASS) {
        print_error("[  ERROR   ] %s: group setup failed\n", group_name);
        return (int)count;
    }
    for (size_t i = 0; i < count; ++i) {
        const struct CMUnitTest *t = &tests[i];
        void *state = t->initial_state != NULL ? t->initial_state : group_state;
        print_message("[ RUN      ] %s\n", t->name);
        int result = RESULT_PASS;
        if (t->setup_func != NULL) {
            result = run_guarded(NULL, t->setup_func, &state);
        }
        if (result == RESULT_PASS) {
            result = run_guarded(t->test_func, NULL, &state);
            if (t->teardown_func != NULL && run_guarded(NULL, t->teardown_func, &state) != RESULT_PASS &&
                result == RESULT_PASS) {
                result = RESULT_FAIL;
            }
        }
        fflush(stderr);
        if (result == RESULT_PASS) {
            ++passed;
            print_message("[       OK ] %s\n", t->name);
        } else if (result == RESULT_SKIP) {
            ++skipped;
            print_message("[  SKIPPED ] %s\n", t->name);
        } else {
            ++failed;
            print_error("[  FAILED  ] %s\n", t->name);
        }
    }
    if (group_teardown != NULL && run_guarded(NULL, group_teardown, &group_state) != RESULT_PASS) {
        print_error("[  ERROR   ] %s: group teardown failed\n", group_name);
        ++failed;
    }
    print_message("[==========] %s: %u test(s) run.\n", group_name, (unsigned)count);
    print_message("[  PASSED  ] %u test(s).\n", (unsigned)passed);
    if (skipped != 0u) {
        print_message("[  SKIPPED ] %u test(s).\n", (unsigned)skipped);
    }
    if (failed != 0u) {
        print_error("[  FAILED  ] %u test(s).\n", (unsigned)failed);
    }
    fflush(NULL);
    return (int)failed;
}
