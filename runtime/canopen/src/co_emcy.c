/* co_emcy.c - EMCY consumer: decode an emergency frame. */
#include "co/co.h"

int co_emcy_decode(const co_frame_t *f, co_emcy_t *out)
{
    if (f == NULL || out == NULL)
        return CO_ERR_ARG;
    if (f->id <= 0x080u || f->id > 0x080u + CO_NODE_ID_MAX)
        return 0;
    if (f->len != 8u)
        return CO_ERR_FRAME;
    out->node_id = (uint8_t)(f->id - 0x080u);
    out->error_code = (uint16_t)(f->data[0] | (f->data[1] << 8));
    out->error_register = f->data[2];
    for (unsigned i = 0; i < 5u; i++)
        out->vendor[i] = f->data[3u + i];
    return 1;
}
