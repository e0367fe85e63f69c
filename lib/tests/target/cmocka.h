/*
 * The subset of cmocka 1.1 (https://cmocka.org) the library's unit tests
 * use, for bare-metal targets where cmocka itself does not build (no
 * arm-none-eabi package; it needs signals and the heap). Same names and
 * semantics: a failed assertion prints what failed and where, and ends the
 * test with longjmp; cmocka_run_group_tests runs each test with its
 * setup/teardown and returns the number of failed tests. No mocks
 * (will_return, expect_*), no test_malloc leak checks: the library has no
 * heap and the tests use neither. The target build puts this directory on
 * the include path (-isystem, like the real header) so that check.h's
 * <cmocka.h> is this file. Implementation: cmocka_target.c.
 */
#ifndef SVSDP_CMOCKA_TARGET_H
#define SVSDP_CMOCKA_TARGET_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

typedef uintmax_t LargestIntegralType;

#define cast_to_largest_integral_type(value) ((LargestIntegralType)(value))
#define cast_ptr_to_largest_integral_type(value) ((LargestIntegralType)(uintptr_t)(value))

typedef void (*CMUnitTestFunction)(void **state);
typedef int (*CMFixtureFunction)(void **state);

struct CMUnitTest {
    const char *name;
    CMUnitTestFunction test_func;
    CMFixtureFunction setup_func;
    CMFixtureFunction teardown_func;
    void *initial_state;
};

#define cmocka_unit_test(f) { #f, f, NULL, NULL, NULL }
#define cmocka_unit_test_setup(f, setup) { #f, f, setup, NULL, NULL }
#define cmocka_unit_test_teardown(f, teardown) { #f, f, NULL, teardown, NULL }
#define cmocka_unit_test_setup_teardown(f, setup, teardown) { #f, f, setup, teardown, NULL }
#define cmocka_unit_test_prestate(f, state) { #f, f, NULL, NULL, state }
#define cmocka_unit_test_prestate_setup_teardown(f, setup, teardown, state) { #f, f, setup, teardown, state }

#define cmocka_run_group_tests(group_tests, group_setup, group_teardown)                                  \
    _cmocka_run_group_tests(#group_tests, group_tests, sizeof(group_tests) / sizeof((group_tests)[0]), \
                            group_setup, group_teardown)
#define cmocka_run_group_tests_name(group_name, group_tests, group_setup, group_teardown)                  \
    _cmocka_run_group_tests(group_name, group_tests, sizeof(group_tests) / sizeof((group_tests)[0]), \
                            group_setup, group_teardown)

int _cmocka_run_group_tests(const char *group_name, const struct CMUnitTest *tests, size_t count,
                            CMFixtureFunction group_setup, CMFixtureFunction group_teardown);

void print_message(const char *format, ...) __attribute__((format(printf, 1, 2)));
void print_error(const char *format, ...) __attribute__((format(printf, 1, 2)));

/* End the running test as failed (or skipped); never returns. */
void _fail(const char *file, int line) __attribute__((noreturn));
void _skip(const char *file, int line) __attribute__((noreturn));

#define fail() _fail(__FILE__, __LINE__)
#define skip() _skip(__FILE__, __LINE__)
#define fail_msg(msg, ...)                              \
    do {                                                \
        print_error("ERROR: " msg "\n", ##__VA_ARGS__); \
        fail();                                         \
    } while (0)

void _assert_true(LargestIntegralType result, const char *expression, const char *file, int line);
void _assert_int_equal(LargestIntegralType a, LargestIntegralType b, const char *file, int line);
void _assert_int_not_equal(LargestIntegralType a, LargestIntegralType b, const char *file, int line);
void _assert_return_code(LargestIntegralType result, size_t rlen, LargestIntegralType error,
                         const char *expression, const char *file, int line);
void _assert_float_equal(float a, float b, float epsilon, const char *file, int line);
void _assert_float_not_equal(float a, float b, float epsilon, const char *file, int line);
void _assert_string_equal(const char *a, const char *b, const char *file, int line);
void _assert_string_not_equal(const char *a, const char *b, const char *file, int line);
void _assert_memory_equal(const void *a, const void *b, size_t size, const char *file, int line);
void _assert_memory_not_equal(const void *a, const void *b, size_t size, const char *file, int line);
void _assert_in_range(LargestIntegralType value, LargestIntegralType minimum, LargestIntegralType maximum,
                      const char *file, int line);
void _assert_not_in_range(LargestIntegralType value, LargestIntegralType minimum, LargestIntegralType maximum,
                          const char *file, int line);
void _assert_in_set(LargestIntegralType value, const LargestIntegralType values[], size_t count,
                    const char *file, int line);
void _assert_not_in_set(LargestIntegralType value, const LargestIntegralType values[], size_t count,
                        const char *file, int line);

#define assert_true(c) _assert_true(cast_to_largest_integral_type(c), #c, __FILE__, __LINE__)
#define assert_false(c) _assert_true(!(cast_to_largest_integral_type(c)), #c, __FILE__, __LINE__)
#define assert_non_null(c) _assert_true(cast_ptr_to_largest_integral_type(c), #c, __FILE__, __LINE__)
#define assert_null(c) _assert_true(!(cast_ptr_to_largest_integral_type(c)), #c, __FILE__, __LINE__)
#define assert_return_code(rc, error)                                                                   \
    _assert_return_code(cast_to_largest_integral_type(rc), sizeof(rc), cast_to_largest_integral_type(error), \
                        #rc, __FILE__, __LINE__)
#define assert_ptr_equal(a, b) \
    _assert_int_equal(cast_ptr_to_largest_integral_type(a), cast_ptr_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_ptr_not_equal(a, b)                                                                       \
    _assert_int_not_equal(cast_ptr_to_largest_integral_type(a), cast_ptr_to_largest_integral_type(b), \
                          __FILE__, __LINE__)
#define assert_int_equal(a, b) \
    _assert_int_equal(cast_to_largest_integral_type(a), cast_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_int_not_equal(a, b) \
    _assert_int_not_equal(cast_to_largest_integral_type(a), cast_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_float_equal(a, b, epsilon) _assert_float_equal((float)(a), (float)(b), (float)(epsilon), __FILE__, __LINE__)
#define assert_float_not_equal(a, b, epsilon) \
    _assert_float_not_equal((float)(a), (float)(b), (float)(epsilon), __FILE__, __LINE__)
#define assert_string_equal(a, b) _assert_string_equal((a), (b), __FILE__, __LINE__)
#define assert_string_not_equal(a, b) _assert_string_not_equal((a), (b), __FILE__, __LINE__)
#define assert_memory_equal(a, b, size) _assert_memory_equal((a), (b), (size), __FILE__, __LINE__)
#define assert_memory_not_equal(a, b, size) _assert_memory_not_equal((a), (b), (size), __FILE__, __LINE__)
#define assert_in_range(value, minimum, maximum)                                                 \
    _assert_in_range(cast_to_largest_integral_type(value), cast_to_largest_integral_type(minimum), \
                     cast_to_largest_integral_type(maximum), __FILE__, __LINE__)
#define assert_not_in_range(value, minimum, maximum)                                                 \
    _assert_not_in_range(cast_to_largest_integral_type(value), cast_to_largest_integral_type(minimum), \
                         cast_to_largest_integral_type(maximum), __FILE__, __LINE__)
#define assert_in_set(value, values, number_of_values) \
    _assert_in_set(cast_to_largest_integral_type(value), (values), (number_of_values), __FILE__, __LINE__)
#define assert_not_in_set(value, values, number_of_values) \
    _assert_not_in_set(cast_to_largest_integral_type(value), (values), (number_of_values), __FILE__, __LINE__)

#endif /* SVSDP_CMOCKA_TARGET_H */
