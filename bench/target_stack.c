/* The stack the controller's calls use on the Cortex-M4F, measured on
 * QEMU's mps2-an386 (`make bench-target`, docs/target.md): before each call
 * the free stack below is painted, afterwards the deepest overwritten word
 * gives the bytes the call used, newlib's libm included (the static sums
 * of bench/target_sizes.py leave libm out). The code is lib-arm's; the
 * stack depth an instruction sequence reaches does not depend on the
 * model's timing, so this number holds for the target (a time would not).
 * The calls: svsdp_design on the bench model (lib/tests/bench_model.h),
 * then svsdp_controller_step through ENABLE (pressurizing from 20 bar), a
 * move, STOP, HOLD, RESUME, QUICK_STOP and a fault (every state; the
 * program fails unless each was reached), the largest use over them. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "bench_model.h"
#include "svsdp/controller.h"

#define PROBE_BYTES 4096u
#define PAINT 0xC0FFEE11u

typedef void (*call_t)(void *);

/* Bytes of stack below this frame that fn(arg) used. */
static __attribute__((noinline)) uint32_t stack_of(call_t fn, void *arg) {
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    volatile uint32_t *const lo = sp - PROBE_BYTES / 4u;
    for (volatile uint32_t *w = lo; w < sp - 4; ++w) { /* the free stack, 16 bytes off this frame */
        *w = PAINT;
    }
    fn(arg);
    const volatile uint32_t *w = lo;
    while (w < sp && *w == PAINT) {
        ++w;
    }
    return (uint32_t)((uintptr_t)sp - (uintptr_t)w);
}

typedef struct {
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    svsdp_controller_params_t p;
    svsdp_controller_state_t s;
    svsdp_controller_inputs_t in;
    svsdp_controller_outputs_t out;
    int rc;
} rig_t;

static void call_design(void *arg) {
    rig_t *r = arg;
    r->rc = svsdp_design(&r->m, &r->t, &r->p, NULL);
}

static void call_step(void *arg) {
    rig_t *r = arg;
    svsdp_controller_step(&r->p, &r->s, &r->in, &r->out);
}

static rig_t rig; /* the bench's only state: keeps the probe's frame small */

static unsigned visited; /* the states the cycles ended in, a bit each */

/* One cycle with request; the measured position follows the reference. */
static uint32_t cycle(int32_t request, svsdp_real target_m) {
    rig.in.request = request;
    rig.in.target_m = target_m;
    const uint32_t used = stack_of(call_step, &rig);
    rig.in.x_m = rig.out.x_ref_m;
    visited |= 1u << rig.out.state;
    return used;
}

int main(void) {
    bench_model(&rig.m, &rig.t);
    rig.t.speed_deviation_radps = 1e9f, rig.t.crosscheck_speed_min_radps = 1e9f; /* no plant */
    const uint32_t design = stack_of(call_design, &rig);
    if (rig.rc != SVSDP_OK || svsdp_controller_init(&rig.p, &rig.s, 0.3f) != SVSDP_OK) {
        printf("target_stack: the design failed (%d)\n", rig.rc);
        return 1;
    }
    memset(&rig.in, 0, sizeof rig.in);
    rig.in.x_m = 0.3f, rig.in.dt_s = 1.0e-3f;
    rig.in.drive_status = SVSDP_DRIVE_ENABLED;
    uint32_t step = cycle(SVSDP_REQUEST_NONE, 0.0f); /* DISABLED */
    rig.in.pA_Pa = rig.in.pB_Pa = 20.0e5f; /* below pset: PRESSURIZING strokes */
    for (int k = 0; k < 300; ++k) {
        const uint32_t u = cycle(k == 0 ? SVSDP_REQUEST_ENABLE : SVSDP_REQUEST_NONE, 0.0f);
        step = u > step ? u : step;
    }
    rig.in.pA_Pa = rig.in.pB_Pa = 35.0e5f;
    rig.in.force_N = 1000.0f; /* FORCE's setpoint (read with that request only) */
    const struct {
        int32_t request;
        svsdp_real target_m;
        int cycles;
    } program[] = {{SVSDP_REQUEST_NONE, 0.0f, 1000},  {SVSDP_REQUEST_MOVE, 0.6f, 600}, {SVSDP_REQUEST_STOP, 0.0f, 500},
                   {SVSDP_REQUEST_MOVE, 0.3f, 600},   {SVSDP_REQUEST_HOLD, 0.0f, 500}, {SVSDP_REQUEST_RESUME, 0.0f, 300},
                   {SVSDP_REQUEST_FORCE, 0.0f, 300},  {SVSDP_REQUEST_QUICK_STOP, 0.0f, 300}};
    for (size_t i = 0; i < sizeof program / sizeof program[0]; ++i) {
        uint32_t used = cycle(program[i].request, program[i].target_m);
        for (int k = 0; k < program[i].cycles; ++k) {
            const uint32_t u = cycle(SVSDP_REQUEST_NONE, 0.0f);
            used = u > used ? u : used;
        }
        step = used > step ? used : step;
    }
    (void)cycle(SVSDP_REQUEST_ENABLE, 0.0f);
    rig.in.pB_Pa = (svsdp_real)NAN; /* a STOP 0 fault */
    const uint32_t fault = cycle(SVSDP_REQUEST_NONE, 0.0f);
    step = fault > step ? fault : step;
    printf("stack used on the Cortex-M4F (QEMU mps2-an386, lib-arm's code, libm included), bytes:\n");
    printf("  svsdp_design           %lu\n", (unsigned long)design);
    printf("  svsdp_controller_step  %lu, the largest over cycles in", (unsigned long)step);
    for (int st = 0; st < SVSDP_STATE_COUNT; ++st) {
        if ((visited >> st) & 1u) {
            printf(" %s", svsdp_state_name(st));
        }
    }
    printf("\n");
    return visited == (1u << SVSDP_STATE_COUNT) - 1u ? 0 : 1; /* every state's path, or the number means less */
}
