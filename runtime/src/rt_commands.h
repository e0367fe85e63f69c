/*
 * rt_commands.h - what the cycle does with DDS commands and setpoints
 * before the controller sees them: checks, the order they take effect in,
 * and the tally of what was rejected and why. No DDS, no allocation, no
 * system call: the cycle calls all of it.
 *
 * Order within a cycle: the stop commands (rt_dds_take_stops) first, the
 * strongest of them (DISABLE > QUICK_STOP > STOP > HOLD) as this cycle's
 * request, whatever else is queued; a stop supersedes every command sent
 * before it that has not taken effect yet. Then, in a cycle without a stop,
 * the oldest pending command; then the newest setpoint; then the program.
 * An ENABLE refused for INPUTS_NOT_READY stays pending (held) for up to
 * io.enable_wait, tried again each cycle, and is rejected after that.
 */
#ifndef SVSDP_RT_COMMANDS_H
#define SVSDP_RT_COMMANDS_H

#include <stddef.h>
#include <stdint.h>

#include "rt_dds.h"
#include "svsdp/supervisor.h"

/* Why a command or setpoint was rejected: the controller's refusals
 * (svsdp_refusal_t 1 .. SVSDP_REFUSAL_COUNT - 1) and the runtime's own. */
enum {
    RT_REASON_UNKNOWN_COMMAND = SVSDP_REFUSAL_COUNT, /* a kind outside CommandKind */
    RT_REASON_SUPERSEDED_BY_STOP,                     /* a stop command came after it */
    RT_REASON_QUEUE_FULL,                             /* more pending commands than RT_PENDING_MAX */
    RT_REASON_RATE_LIMITED,                           /* over its writer's dds.command_rate_limit */
    RT_REASON_SHUTTING_DOWN,                          /* arrived during the stop at exit */
    RT_REASON_COUNT
};

/* Name of a reason ("?" when unknown). */
const char *rt_reason_name(int reason);

/* Counts by outcome and reason, and the newest rejection as text. */
typedef struct {
    uint64_t accepted, rejected;
    uint64_t by_reason[RT_REASON_COUNT];
    char last[128];
} rt_tally_t;

void rt_tally_accept(rt_tally_t *t);
/* Count one rejection; `what` describes it ("12 MOVE_TO", "7 0.9 m"). */
void rt_tally_reject(rt_tally_t *t, int reason, const char *what);
/* Add n rejections counted elsewhere (the bridge's rate limiter). */
void rt_tally_add(rt_tally_t *t, int reason, uint64_t n, const char *what);
/* "RATE_LIMITED=12 IN_FAULT=1" (nonzero reasons, in reason order) into buf. */
void rt_tally_format(const rt_tally_t *t, char *buf, size_t size);

/* Name of a command kind ("?" when unknown). */
const char *rt_command_name(int32_t kind);

/* What a command asks of the cycle. */
typedef enum {
    RT_ACTION_REQUEST = 0,   /* a controller request (*request, *target_m) */
    RT_ACTION_START = 1,     /* START_TRAJECTORY: run the program's moves */
    RT_ACTION_REJECT = 2     /* rejected before the controller (*reason) */
} rt_action_t;

/* Check a (non-stop) command against the software end limits of `limits`:
 * its action, the request and target for RT_ACTION_REQUEST, the reason for
 * RT_ACTION_REJECT (UNKNOWN_COMMAND, TARGET_INVALID, TARGET_BEYOND_LIMIT). */
rt_action_t rt_command_check(const rt_command_t *c, const svsdp_supervisor_params_t *limits, int *request,
                             double *target_m, int *reason);

/* 0 for a setpoint that may start a move, else the reason
 * (TARGET_INVALID: not finite; TARGET_BEYOND_LIMIT: outside the limits). */
int rt_setpoint_check(const rt_setpoint_t *sp, const svsdp_supervisor_params_t *limits);

/* The controller request of the strongest stop in bits (1 << RT_STOP_*),
 * its RT_STOP_* in *which; SVSDP_REQUEST_NONE when bits is 0. */
int rt_stop_request(unsigned bits, int *which);

/* The pending commands: a ring the cycle fills from the bridge's queue. */
#define RT_PENDING_MAX 64

typedef struct {
    rt_command_t ring[RT_PENDING_MAX];
    unsigned head, count;
    int held;                /* the head is an ENABLE waiting for fresh inputs */
    int64_t held_until_ns;   /* until when (CLOCK_MONOTONIC), 0 when none waits */
} rt_pending_t;

void rt_pending_init(rt_pending_t *q);
/* Append; a full ring rejects c (QUEUE_FULL) in t. */
void rt_pending_push(rt_pending_t *q, const rt_command_t *c, rt_tally_t *t);
/* Reject (SUPERSEDED_BY_STOP) every pending command sent before the stop
 * commands counted up to stops_count (rt_stops_t.count). */
void rt_pending_supersede(rt_pending_t *q, uint32_t stops_count, rt_tally_t *t);
/* Reject every pending command with reason. */
void rt_pending_reject_all(rt_pending_t *q, int reason, rt_tally_t *t);
/* The oldest pending command: 1 and *out, or 0 when none. */
int rt_pending_peek(const rt_pending_t *q, rt_command_t *out);
/* Drop the oldest (after it took effect or was rejected). */
void rt_pending_pop(rt_pending_t *q);

#endif
