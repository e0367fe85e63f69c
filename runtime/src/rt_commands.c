/* Commands and setpoints before the controller (rt_commands.h). */
#include "rt_commands.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

const char *rt_reason_name(int reason) {
    static const char *const own[RT_REASON_COUNT - SVSDP_REFUSAL_COUNT] = {
        "UNKNOWN_COMMAND", "SUPERSEDED_BY_STOP", "QUEUE_FULL", "RATE_LIMITED", "SHUTTING_DOWN"};
    if (reason >= SVSDP_REFUSAL_COUNT && reason < RT_REASON_COUNT) {
        return own[reason - SVSDP_REFUSAL_COUNT];
    }
    return svsdp_refusal_name(reason);
}

void rt_tally_accept(rt_tally_t *t) { t->accepted++; }

void rt_tally_add(rt_tally_t *t, int reason, uint64_t n, const char *what) {
    if (n == 0) {
        return;
    }
    t->rejected += n;
    if (reason > 0 && reason < RT_REASON_COUNT) {
        t->by_reason[reason] += n;
    }
    snprintf(t->last, sizeof t->last, "%s: %s", what, rt_reason_name(reason));
}

void rt_tally_reject(rt_tally_t *t, int reason, const char *what) { rt_tally_add(t, reason, 1, what); }

void rt_tally_format(const rt_tally_t *t, char *buf, size_t size) {
    size_t used = 0;
    if (size == 0) {
        return;
    }
    buf[0] = '\0';
    for (int r = 1; r < RT_REASON_COUNT && used < size; ++r) {
        if (t->by_reason[r] != 0) {
            const int n = snprintf(buf + used, size - used, "%s%s=%llu", used ? " " : "", rt_reason_name(r),
                                   (unsigned long long)t->by_reason[r]);
            used += n > 0 ? (size_t)n : 0;
        }
    }
}

const char *rt_command_name(int32_t kind) {
    static const char *const names[RT_COMMAND_KINDS] = {"ENABLE",      "DISABLE", "START_TRAJECTORY",
                                                        "HOLD",        "RESUME",  "RESET_FAULT",
                                                        "MOVE_TO",     "STOP",    "QUICK_STOP"};
    return (kind >= 0 && kind < RT_COMMAND_KINDS) ? names[kind] : "?";
}

static int target_reason(double x_m, const svsdp_supervisor_params_t *limits) {
    if (!isfinite(x_m)) {
        return SVSDP_REFUSAL_TARGET_INVALID;
    }
    if (x_m < (double)limits->target_min_m || x_m > (double)limits->target_max_m) {
        return SVSDP_REFUSAL_TARGET_BEYOND_LIMIT;
    }
    return 0;
}

rt_action_t rt_command_check(const rt_command_t *c, const svsdp_supervisor_params_t *limits, int *request,
                             double *target_m, int *reason) {
    *request = SVSDP_REQUEST_NONE;
    *target_m = NAN;
    *reason = 0;
    switch (c->kind) {
    case RT_COMMAND_ENABLE: *request = SVSDP_REQUEST_ENABLE; break;
    case RT_COMMAND_DISABLE: *request = SVSDP_REQUEST_DISABLE; break;
    case RT_COMMAND_HOLD: *request = SVSDP_REQUEST_HOLD; break;
    case RT_COMMAND_RESUME: *request = SVSDP_REQUEST_RESUME; break;
    case RT_COMMAND_RESET_FAULT: *request = SVSDP_REQUEST_RESET_FAULT; break;
    case RT_COMMAND_STOP: *request = SVSDP_REQUEST_STOP; break;
    case RT_COMMAND_QUICK_STOP: *request = SVSDP_REQUEST_QUICK_STOP; break;
    case RT_COMMAND_START_TRAJECTORY: return RT_ACTION_START;
    case RT_COMMAND_MOVE_TO:
        *reason = target_reason(c->target_m, limits);
        if (*reason != 0) {
            return RT_ACTION_REJECT;
        }
        *request = SVSDP_REQUEST_MOVE;
        *target_m = c->target_m;
        break;
    default:
        *reason = RT_REASON_UNKNOWN_COMMAND;
        return RT_ACTION_REJECT;
    }
    return RT_ACTION_REQUEST;
}

int rt_setpoint_check(const rt_setpoint_t *sp, const svsdp_supervisor_params_t *limits) {
    return target_reason(sp->x_m, limits);
}

int rt_stop_request(unsigned bits, int *which) {
    static const int requests[RT_STOPS] = {SVSDP_REQUEST_DISABLE, SVSDP_REQUEST_QUICK_STOP, SVSDP_REQUEST_STOP,
                                           SVSDP_REQUEST_HOLD};
    for (int i = 0; i < RT_STOPS; ++i) {
        if (bits & (1u << i)) {
            *which = i;
            return requests[i];
        }
    }
    *which = -1;
    return SVSDP_REQUEST_NONE;
}

void rt_pending_init(rt_pending_t *q) { memset(q, 0, sizeof *q); }

static void describe(const rt_command_t *c, char *buf, size_t size) {
    snprintf(buf, size, "%u %s", (unsigned)c->id, rt_command_name(c->kind));
}

void rt_pending_push(rt_pending_t *q, const rt_command_t *c, rt_tally_t *t) {
    if (q->count == RT_PENDING_MAX) {
        char what[48];
        describe(c, what, sizeof what);
        rt_tally_reject(t, RT_REASON_QUEUE_FULL, what);
        return;
    }
    q->ring[(q->head + q->count) % RT_PENDING_MAX] = *c;
    q->count++;
}

void rt_pending_supersede(rt_pending_t *q, uint32_t stops_count, rt_tally_t *t) {
    /* compact in place, in order: what came after the stops keeps its turn */
    unsigned kept = 0;
    for (unsigned i = 0; i < q->count; ++i) {
        const rt_command_t c = q->ring[(q->head + i) % RT_PENDING_MAX];
        if ((int32_t)(stops_count - c.stops_before) > 0) {
            char what[48];
            describe(&c, what, sizeof what);
            rt_tally_reject(t, RT_REASON_SUPERSEDED_BY_STOP, what);
            if (i == 0) {
                q->held = 0; /* the ENABLE that waited is gone */
                q->held_until_ns = 0;
            }
        } else {
            q->ring[(q->head + kept) % RT_PENDING_MAX] = c;
            kept++;
        }
    }
    q->count = kept;
}

void rt_pending_reject_all(rt_pending_t *q, int reason, rt_tally_t *t) {
    rt_command_t c;
    while (rt_pending_peek(q, &c)) {
        char what[48];
        describe(&c, what, sizeof what);
        rt_tally_reject(t, reason, what);
        rt_pending_pop(q);
    }
}

int rt_pending_peek(const rt_pending_t *q, rt_command_t *out) {
    if (q->count == 0) {
        return 0;
    }
    *out = q->ring[q->head];
    return 1;
}

void rt_pending_pop(rt_pending_t *q) {
    if (q->count == 0) {
        return;
    }
    q->head = (q->head + 1) % RT_PENDING_MAX;
    q->count--;
    q->held = 0;
    q->held_until_ns = 0;
}
