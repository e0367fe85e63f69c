/* co_test_sizes.c - the sizes of the CANopen core's structs, for the cffi
 * ABI-mode cross-check (tests/test_canopen_core.py compares them with its
 * cdef). Linked into build/lib/libsvsdp_canopen_test.so only. */
#include "co/co.h"

size_t co_test_sizeof(int which);

size_t co_test_sizeof(int which)
{
    switch (which) {
    case 0: return sizeof(co_frame_t);
    case 1: return sizeof(co_hb_t);
    case 2: return sizeof(co_sdo_client_t);
    case 3: return sizeof(co_pdo_entry_t);
    case 4: return sizeof(co_pdo_map_t);
    case 5: return sizeof(co_sync_t);
    case 6: return sizeof(co_emcy_t);
    case 7: return sizeof(co_402_t);
    default: return 0u;
    }
}
