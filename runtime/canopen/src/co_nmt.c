/* co_nmt.c - NMT master commands; boot-up and heartbeat consumer. */
#include "co/co.h"

int co_nmt_command(co_nmt_cmd_t cmd, uint8_t node_id, co_frame_t *out)
{
    if (out == NULL || node_id > CO_NODE_ID_MAX)
        return CO_ERR_ARG;
    switch (cmd) {
    case CO_NMT_START:
    case CO_NMT_STOP:
    case CO_NMT_PRE_OPERATIONAL:
    case CO_NMT_RESET_NODE:
    case CO_NMT_RESET_COMMUNICATION:
        break;
    default:
        return CO_ERR_ARG;
    }
    *out = (co_frame_t){.id = 0x000u, .len = 2u};
    out->data[0] = (uint8_t)cmd;
    out->data[1] = node_id;
    return CO_OK;
}

int co_hb_init(co_hb_t *hb, uint8_t node_id, uint32_t consumer_time_us)
{
    if (hb == NULL || node_id == 0u || node_id > CO_NODE_ID_MAX)
        return CO_ERR_ARG;
    *hb = (co_hb_t){.node_id = node_id, .consumer_time_us = consumer_time_us, .state = CO_NMT_STATE_UNKNOWN};
    return CO_OK;
}

int co_hb_feed(co_hb_t *hb, const co_frame_t *f, uint64_t now_us)
{
    if (hb == NULL || f == NULL)
        return CO_ERR_ARG;
    if (f->id != 0x700u + hb->node_id)
        return 0;
    if (f->len != 1u)
        return CO_ERR_FRAME;
    uint8_t s = (uint8_t)(f->data[0] & 0x7Fu);
    hb->state = (co_nmt_state_t)s;
    hb->seen = 1;
    hb->last_us = now_us;
    hb->heartbeats++;
    if (s == (uint8_t)CO_NMT_STATE_BOOTUP)
        hb->bootups++;
    return 1;
}

co_hb_status_t co_hb_status(const co_hb_t *hb, uint64_t now_us)
{
    if (!hb->seen)
        return CO_HB_MISSING;
    if (hb->consumer_time_us != 0u && now_us > hb->last_us && now_us - hb->last_us > hb->consumer_time_us)
        return CO_HB_TIMEOUT;
    return CO_HB_OK;
}

int co_nmt_node_ok(const co_hb_t *hb, uint64_t now_us, int want_operational)
{
    if (co_hb_status(hb, now_us) != CO_HB_OK)
        return 0;
    if (want_operational)
        return hb->state == CO_NMT_STATE_OPERATIONAL;
    return hb->state != CO_NMT_STATE_BOOTUP;
}
