/* co_sdo_client.c - non-blocking SDO client: expedited and segmented
 * download and upload (CiA 301 7.2.4.3), one transfer at a time. */
#include <string.h>

#include "co/co.h"

enum {
    PH_IDLE = 0,
    PH_DL_INIT,   /* download initiate sent, waiting for 0x60 */
    PH_DL_SEG,    /* download segment sent, waiting for 0x20|t */
    PH_UL_INIT,   /* upload initiate sent, waiting for 0x4x */
    PH_UL_SEG,    /* upload segment request sent, waiting for 0x0x */
    PH_END        /* finished: result DONE or ERROR */
};

int co_sdo_client_init(co_sdo_client_t *c, uint8_t node_id, uint32_t timeout_us)
{
    if (c == NULL || node_id == 0u || node_id > CO_NODE_ID_MAX || timeout_us == 0u)
        return CO_ERR_ARG;
    *c = (co_sdo_client_t){.node_id = node_id, .timeout_us = timeout_us, .result = CO_SDO_IDLE};
    return CO_OK;
}

static int busy(const co_sdo_client_t *c)
{
    return c->phase != PH_IDLE && c->phase != PH_END;
}

static void request(co_sdo_client_t *c, uint8_t cmd, uint64_t now_us)
{
    c->tx = (co_frame_t){.id = 0x600u + c->node_id, .len = 8u};
    c->tx.data[0] = cmd;
    c->tx_pending = 1;
    c->deadline_us = now_us + c->timeout_us;
}

static void put_mux(co_sdo_client_t *c)
{
    c->tx.data[1] = (uint8_t)(c->index & 0xFFu);
    c->tx.data[2] = (uint8_t)(c->index >> 8);
    c->tx.data[3] = c->subindex;
}

/* Queue the next download segment: up to 7 bytes from c->size. */
static void download_segment(co_sdo_client_t *c, uint64_t now_us)
{
    size_t n = c->capacity - c->size;
    if (n > 7u)
        n = 7u;
    int last = c->size + n == c->capacity;
    request(c, (uint8_t)(c->toggle | ((7u - n) << 1) | (last ? 1u : 0u)), now_us);
    if (n > 0u)
        memcpy(&c->tx.data[1], c->tx_data + c->size, n);
    c->size += n;
    c->phase = PH_DL_SEG;
}

static void finish(co_sdo_client_t *c, co_sdo_result_t r)
{
    c->phase = PH_END;
    c->result = r;
}

/* End with an abort frame pending (this client aborts). */
static void local_abort(co_sdo_client_t *c, uint32_t code)
{
    c->tx = (co_frame_t){.id = 0x600u + c->node_id, .len = 8u};
    c->tx.data[0] = 0x80u;
    put_mux(c);
    for (unsigned i = 0; i < 4u; i++)
        c->tx.data[4u + i] = (uint8_t)(code >> (8u * i));
    c->tx_pending = 1;
    c->abort_code = code;
    c->abort_by_server = 0;
    finish(c, CO_SDO_ERROR);
}

static void begin(co_sdo_client_t *c, uint16_t index, uint8_t subindex)
{
    c->index = index;
    c->subindex = subindex;
    c->size = 0u;
    c->indicated = 0u;
    c->toggle = 0u;
    c->abort_code = 0u;
    c->abort_by_server = 0;
    c->result = CO_SDO_WAIT;
}

int co_sdo_start_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, const uint8_t *data,
                          size_t len, uint64_t now_us)
{
    if (c == NULL || (data == NULL && len > 0u) || (uint64_t)len > UINT32_MAX)
        return CO_ERR_ARG;
    if (busy(c))
        return CO_ERR_BUSY;
    begin(c, index, subindex);
    c->tx_data = data;
    c->capacity = len;
    if (len >= 1u && len <= 4u) {  /* expedited, size indicated */
        request(c, (uint8_t)(0x23u | ((4u - len) << 2)), now_us);
        memcpy(&c->tx.data[4], data, len);
        c->size = len;
    } else {  /* segmented, size indicated */
        request(c, 0x21u, now_us);
        for (unsigned i = 0; i < 4u; i++)
            c->tx.data[4u + i] = (uint8_t)((uint64_t)len >> (8u * i));
    }
    put_mux(c);
    c->phase = PH_DL_INIT;
    return CO_OK;
}

int co_sdo_start_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, size_t capacity,
                        uint64_t now_us)
{
    if (c == NULL || buf == NULL)
        return CO_ERR_ARG;
    if (busy(c))
        return CO_ERR_BUSY;
    begin(c, index, subindex);
    c->rx_buf = buf;
    c->capacity = capacity;
    request(c, 0x40u, now_us);
    put_mux(c);
    c->phase = PH_UL_INIT;
    return CO_OK;
}

static int same_mux(const co_sdo_client_t *c, const co_frame_t *f)
{
    return f->data[1] == (uint8_t)(c->index & 0xFFu) && f->data[2] == (uint8_t)(c->index >> 8) &&
           f->data[3] == c->subindex;
}

int co_sdo_feed(co_sdo_client_t *c, const co_frame_t *f, uint64_t now_us)
{
    if (c == NULL || f == NULL)
        return CO_ERR_ARG;
    /* a response before our request went out answers nothing of ours (a
     * late one to an earlier transfer): ignored, else a finished transfer
     * would still send its stale request */
    if (f->id != 0x580u + c->node_id || !busy(c) || c->tx_pending)
        return 0;
    if (f->len != 8u)
        return CO_ERR_FRAME;
    uint8_t cmd = f->data[0];
    if (cmd == 0x80u) {  /* abort from the server */
        c->abort_code = (uint32_t)f->data[4] | ((uint32_t)f->data[5] << 8) | ((uint32_t)f->data[6] << 16) |
                        ((uint32_t)f->data[7] << 24);
        c->abort_by_server = 1;
        c->tx_pending = 0;
        finish(c, CO_SDO_ERROR);
        return 1;
    }
    unsigned scs = cmd & 0xE0u;
    switch (c->phase) {
    case PH_DL_INIT:
        if (scs != 0x60u) {
            local_abort(c, CO_SDO_ABORT_COMMAND);
        } else if (!same_mux(c, f)) {
            local_abort(c, CO_SDO_ABORT_COMMAND);
        } else if (c->size == c->capacity && c->capacity > 0u) {  /* expedited: done */
            finish(c, CO_SDO_DONE);
        } else {
            download_segment(c, now_us);
        }
        break;
    case PH_DL_SEG:
        if (scs != 0x20u) {
            local_abort(c, CO_SDO_ABORT_COMMAND);
        } else if ((cmd & 0x10u) != c->toggle) {
            local_abort(c, CO_SDO_ABORT_TOGGLE);
        } else {
            c->toggle ^= 0x10u;
            if (c->size == c->capacity)
                finish(c, CO_SDO_DONE);
            else
                download_segment(c, now_us);
        }
        break;
    case PH_UL_INIT:
        if (scs != 0x40u || !same_mux(c, f)) {
            local_abort(c, CO_SDO_ABORT_COMMAND);
        } else if (cmd & 0x02u) {  /* expedited */
            size_t n = (cmd & 0x01u) ? 4u - ((cmd >> 2) & 0x03u) : 4u;
            if (n > c->capacity) {
                local_abort(c, CO_SDO_ABORT_OUT_OF_MEMORY);
            } else {
                memcpy(c->rx_buf, &f->data[4], n);
                c->size = n;
                c->indicated = n;
                finish(c, CO_SDO_DONE);
            }
        } else {
            if (cmd & 0x01u)
                c->indicated = (size_t)((uint32_t)f->data[4] | ((uint32_t)f->data[5] << 8) |
                                        ((uint32_t)f->data[6] << 16) | ((uint32_t)f->data[7] << 24));
            if (c->indicated > c->capacity) {
                local_abort(c, CO_SDO_ABORT_OUT_OF_MEMORY);
            } else {
                request(c, (uint8_t)(0x60u | c->toggle), now_us);
                c->phase = PH_UL_SEG;
            }
        }
        break;
    case PH_UL_SEG:
        if (scs != 0x00u) {
            local_abort(c, CO_SDO_ABORT_COMMAND);
        } else if ((cmd & 0x10u) != c->toggle) {
            local_abort(c, CO_SDO_ABORT_TOGGLE);
        } else {
            size_t n = 7u - ((cmd >> 1) & 0x07u);
            if (c->size + n > c->capacity) {
                local_abort(c, CO_SDO_ABORT_OUT_OF_MEMORY);
            } else {
                memcpy(c->rx_buf + c->size, &f->data[1], n);
                c->size += n;
                c->toggle ^= 0x10u;
                if (cmd & 0x01u) {
                    if (c->indicated != 0u && c->indicated != c->size)
                        local_abort(c, CO_SDO_ABORT_LENGTH);
                    else
                        finish(c, CO_SDO_DONE);
                } else {
                    request(c, (uint8_t)(0x60u | c->toggle), now_us);
                    c->phase = PH_UL_SEG;
                }
            }
        }
        break;
    default:
        return 0;
    }
    return 1;
}

co_sdo_result_t co_sdo_poll(co_sdo_client_t *c, uint64_t now_us, co_frame_t *out)
{
    if (busy(c) && !c->tx_pending && now_us >= c->deadline_us)
        local_abort(c, CO_SDO_ABORT_TIMEOUT);
    if (c->tx_pending) {
        *out = c->tx;
        c->tx_pending = 0;
        if (busy(c))
            c->deadline_us = now_us + c->timeout_us;  /* the response is due from the send on */
        return CO_SDO_SEND;
    }
    if (c->phase == PH_IDLE)
        return CO_SDO_IDLE;
    if (busy(c))
        return CO_SDO_WAIT;
    return (co_sdo_result_t)c->result;
}

int co_sdo_abort(co_sdo_client_t *c, uint32_t code)
{
    if (c == NULL || !busy(c))
        return CO_ERR_ARG;
    local_abort(c, code);
    return CO_OK;
}
