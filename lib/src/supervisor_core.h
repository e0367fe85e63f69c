/* Whether the supervisor lets the drive run, inline (svsdp/supervisor.h),
 * for the controller, which asks twice a cycle: a call costs more than the
 * test. svsdp_supervisor_drive_enabled is this. Private: not installed. */
#ifndef SVSDP_SRC_SUPERVISOR_CORE_H
#define SVSDP_SRC_SUPERVISOR_CORE_H

#include "svsdp/supervisor.h"

/* The states in which the drive is enabled. */
static inline int svsdp_state_enabled(int32_t st) {
    return st == SVSDP_STATE_PRESSURIZING || st == SVSDP_STATE_READY || st == SVSDP_STATE_TRACKING ||
           st == SVSDP_STATE_HOLD || st == SVSDP_STATE_STOPPING || st == SVSDP_STATE_FORCE;
}

static inline int svsdp_drive_enabled_inline(const svsdp_supervisor_state_t *s) {
    return svsdp_state_enabled(s->state) || (s->state == SVSDP_STATE_FAULT && s->fault_holding);
}

#endif /* SVSDP_SRC_SUPERVISOR_CORE_H */
