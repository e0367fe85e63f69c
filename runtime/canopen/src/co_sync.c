/* co_sync.c - SYNC producer. */
#include "co/co.h"

int co_sync_init(co_sync_t *s, uint32_t period_us, uint8_t counter_overflow)
{
    if (s == NULL || counter_overflow == 1u || counter_overflow > 240u)
        return CO_ERR_ARG;
    *s = (co_sync_t){.period_us = period_us, .counter_overflow = counter_overflow, .counter = 1u};
    return CO_OK;
}

void co_sync_frame(co_sync_t *s, co_frame_t *out)
{
    *out = (co_frame_t){.id = CO_SYNC_COB_ID, .len = 0u};
    if (s->counter_overflow != 0u) {
        out->len = 1u;
        out->data[0] = s->counter;
        s->counter = (uint8_t)(s->counter >= s->counter_overflow ? 1u : s->counter + 1u);
    }
}

int co_sync_poll(co_sync_t *s, uint64_t now_us, co_frame_t *out)
{
    if (s == NULL || out == NULL || s->period_us == 0u)
        return CO_ERR_ARG;
    if (!s->started) {
        s->started = 1;
        s->next_us = now_us + s->period_us;
        co_sync_frame(s, out);
        return 1;
    }
    if (now_us < s->next_us)
        return 0;
    uint64_t behind = (now_us - s->next_us) / s->period_us;  /* whole periods missed */
    s->late += (uint32_t)behind;
    s->next_us += (behind + 1u) * s->period_us;
    co_sync_frame(s, out);
    return 1;
}
