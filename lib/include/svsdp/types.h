/*
 * svsdp/types.h - conventions shared by every function block of the SvSDP
 * control library.
 *
 * The library is C99 with no heap, no globals and no OS calls. A block is
 *   - a params struct (constants, validated once by svsdp_<block>_init,
 *     which returns SVSDP_OK or a negative svsdp_status_t),
 *   - a state struct (all of the block's memory; the caller owns it), and
 *   - svsdp_<block>_step(const params *, state *, const inputs *, outputs *):
 *     one cyclic call with this cycle's inputs, dt_s among them. It cannot
 *     fail by contract: problems are reported in the outputs' flags.
 * A step writes every field of its outputs on every path (lib/tests/
 * test_outputs.c checks it with NaN inputs). A non-finite (NaN/inf) input
 * never reaches an output: the block holds its last output, raises
 * SVSDP_FLAG_INPUT_INVALID and writes the other outputs as its header says
 * (0 where there is nothing to hold).
 *
 * svsdp_real is float when SVSDP_REAL_FLOAT is defined at compile time, else
 * double (IEC 61131-3 REAL and LREAL). Both builds pass the tests.
 *
 * Public structs have one layout on every target (for a given svsdp_real):
 *   - a field that holds the values of an enum is an int32_t, never the enum
 *     type, and its comment names the enum (`int32_t state;` commented
 *     `svsdp_state_t`). The size of an enum type is the compiler's choice:
 *     arm-none-eabi-gcc makes these enums 1 byte (-fshort-enums is the AAPCS
 *     default for bare metal), x86 compilers 4 bytes. int32_t holds every
 *     enum constant (they are ints) and is 4 bytes everywhere; the enums stay
 *     as the named constants;
 *   - the other integer fields are int or unsigned, 32 bits on every target
 *     the library supports (the layout check verifies it);
 *   - no pointers (4 bytes on the Cortex-M4F, 8 on x86-64), no bit-fields,
 *     no #if inside a struct.
 * `make lib-abi` (bindings/abi.py) checks it: sizeof, alignment and the
 * offset and size of every field of every public struct, read from the
 * headers, are compared between the Cortex-M4F and the x86-64 build.
 */
#ifndef SVSDP_TYPES_H
#define SVSDP_TYPES_H

#include <math.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef SVSDP_REAL_FLOAT
typedef float svsdp_real;
#define svsdp_sqrt sqrtf
#define svsdp_cbrt cbrtf
#define svsdp_fabs fabsf
#define svsdp_tan tanf
#define svsdp_exp expf
#define svsdp_tanh tanhf
#define svsdp_fmin fminf
#define svsdp_fmax fmaxf
#else
typedef double svsdp_real;
#define svsdp_sqrt sqrt
#define svsdp_cbrt cbrt
#define svsdp_fabs fabs
#define svsdp_tan tan
#define svsdp_exp exp
#define svsdp_tanh tanh
#define svsdp_fmin fmin
#define svsdp_fmax fmax
#endif

/* A literal in the build's real type (keeps -Wdouble-promotion quiet). */
#define SVSDP_R(x) ((svsdp_real)(x))

/* Return codes of the _init and design functions: 0 or negative. */
typedef enum {
    SVSDP_OK = 0,
    SVSDP_E_NULL = -2,    /* a required pointer was NULL */
    SVSDP_E_PARAM = -3,   /* a parameter is NaN/inf or out of its range */
    SVSDP_E_REQUEST = -4  /* a request not allowed now (supervisor) */
} svsdp_status_t;

/* Flags reported by the step functions (bitwise OR in an unsigned `flags`). */
enum {
    SVSDP_FLAG_INPUT_INVALID = 1, /* a NaN/inf input: last output held */
    SVSDP_FLAG_SATURATED = 2,     /* the output was clamped */
    SVSDP_FLAG_RATE_LIMITED = 4,  /* the output rate was limited */
    SVSDP_FLAG_INFEASIBLE = 8,    /* a request could not be met (e.g. valve flow < 0) */
    SVSDP_FLAG_PRESSURE_LIMITED = 16, /* the motion yields to the chamber pressure limit */
    SVSDP_FLAG_LOAD_LIMITED = 32  /* the motion yields to the load (force) limit */
};

/* Nonzero when v is finite (not NaN, not inf); type-generic C99 isfinite. */
#define svsdp_finite(v) isfinite(v)

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_TYPES_H */
