/*
 * fuzz_commands.c - libFuzzer target: the cycle's command and setpoint
 * checks and the pending-command ring (rt_commands.h) on arbitrary command
 * sequences. Each 20-byte record is an operation (push, take a stop, run the
 * head, a setpoint) with an id, a kind (any int32), a target (any double,
 * NaN and inf included) and a stop count. Checks: the ring never holds more
 * than RT_PENDING_MAX, every command ends accepted or rejected exactly once,
 * a rejection names a known reason, a request only comes with a valid
 * target, the tally's text stays terminated.
 */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "rt_commands.h"

static svsdp_supervisor_params_t limits(void) {
    svsdp_supervisor_params_t p;
    memset(&p, 0, sizeof p);
    p.target_min_m = 0.02;
    p.target_max_m = 0.68;
    return p;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const svsdp_supervisor_params_t lim = limits();
    rt_pending_t q;
    rt_tally_t t;
    rt_pending_init(&q);
    memset(&t, 0, sizeof t);
    uint64_t pushed = 0, taken = 0;
    uint32_t stops = 0;
    for (size_t at = 0; at + 20 <= size; at += 20) {
        const uint8_t op = data[at] % 5u;
        rt_command_t c;
        memcpy(&c.id, data + at + 1, 4);
        memcpy(&c.kind, data + at + 5, 4);
        memcpy(&c.target_m, data + at + 9, 8);
        c.stops_before = stops;
        const uint64_t before = t.accepted + t.rejected;
        switch (op) {
        case 0: /* the bridge delivers a command */
            rt_pending_push(&q, &c, &t);
            pushed++;
            break;
        case 1: { /* stop commands arrive: the ones before them are superseded */
            stops += 1u + data[at + 17] % 3u;
            unsigned bits = data[at + 18] & 0xFu;
            int which;
            const int req = rt_stop_request(bits, &which);
            assert((bits == 0u) == (req == SVSDP_REQUEST_NONE));
            assert(bits == 0u || (which >= 0 && which < RT_STOPS && (bits & (1u << which))));
            rt_pending_supersede(&q, stops, &t);
            break;
        }
        case 2: { /* the head takes effect, or is rejected */
            rt_command_t head;
            if (rt_pending_peek(&q, &head)) {
                int request, reason;
                double target;
                const rt_action_t a = rt_command_check(&head, &lim, &request, &target, &reason);
                if (a == RT_ACTION_REJECT) {
                    assert(reason > 0 && reason < RT_REASON_COUNT);
                    rt_tally_reject(&t, reason, "fuzz");
                } else {
                    if (a == RT_ACTION_REQUEST && request == SVSDP_REQUEST_MOVE) {
                        assert(isfinite(target) && target >= 0.02 && target <= 0.68);
                    }
                    rt_tally_accept(&t);
                }
                rt_pending_pop(&q);
                taken++;
            }
            break;
        }
        case 3: { /* a setpoint */
            rt_setpoint_t sp = {c.id, c.target_m};
            const int reason = rt_setpoint_check(&sp, &lim);
            assert(reason == 0 ? (isfinite(sp.x_m) && sp.x_m >= 0.02 && sp.x_m <= 0.68) : reason > 0);
            break;
        }
        default: /* shutting down */
            rt_pending_reject_all(&q, RT_REASON_SHUTTING_DOWN, &t);
            break;
        }
        assert(q.count <= RT_PENDING_MAX);
        assert(t.accepted + t.rejected >= before);
    }
    /* every command delivered is accounted for once: pending, accepted or rejected */
    assert(q.count + t.accepted + t.rejected == pushed);
    assert(taken <= pushed);
    char text[256];
    rt_tally_format(&t, text, sizeof text);
    assert(memchr(text, '\0', sizeof text) != NULL);
    assert(memchr(t.last, '\0', sizeof t.last) != NULL);
    return 0;
}
