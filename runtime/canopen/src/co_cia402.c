/* co_cia402.c - the CiA 402 power state machine as seen from the master:
 * statusword -> state, and a stepper towards a wanted state. */
#include "co/co.h"

co_402_state_t co_402_state(uint16_t sw)
{
    /* CiA 402 (IEC 61800-7-201) table 30: bits 6, 5, 3, 2, 1, 0 */
    switch (sw & 0x4Fu) {
    case 0x00u:
        return CO_402_NOT_READY_TO_SWITCH_ON;  /* x0xx 0000 */
    case 0x40u:
        return CO_402_SWITCH_ON_DISABLED;      /* x1xx 0000 */
    case 0x0Fu:
        return CO_402_FAULT_REACTION_ACTIVE;   /* x0xx 1111 */
    case 0x08u:
        return CO_402_FAULT;                   /* x0xx 1000 */
    default:
        break;
    }
    switch (sw & 0x6Fu) {
    case 0x21u:
        return CO_402_READY_TO_SWITCH_ON;      /* x01x 0001 */
    case 0x23u:
        return CO_402_SWITCHED_ON;             /* x01x 0011 */
    case 0x27u:
        return CO_402_OPERATION_ENABLED;       /* x01x 0111 */
    case 0x07u:
        return CO_402_QUICK_STOP_ACTIVE;       /* x00x 0111 */
    default:
        return CO_402_UNKNOWN;
    }
}

const char *co_402_state_name(co_402_state_t s)
{
    switch (s) {
    case CO_402_NOT_READY_TO_SWITCH_ON: return "not ready to switch on";
    case CO_402_SWITCH_ON_DISABLED: return "switch on disabled";
    case CO_402_READY_TO_SWITCH_ON: return "ready to switch on";
    case CO_402_SWITCHED_ON: return "switched on";
    case CO_402_OPERATION_ENABLED: return "operation enabled";
    case CO_402_QUICK_STOP_ACTIVE: return "quick stop active";
    case CO_402_FAULT_REACTION_ACTIVE: return "fault reaction active";
    case CO_402_FAULT: return "fault";
    default: return "unknown";
    }
}

const char *co_402_transition_name(uint8_t t)
{
    switch (t) {
    case 0: return "0 waiting (not ready to switch on / fault reaction active / unknown statusword)";
    case 2: return "2 shutdown (switch on disabled -> ready to switch on)";
    case 3: return "3 switch on (ready to switch on -> switched on)";
    case 4: return "4 enable operation (switched on -> operation enabled)";
    case 5: return "5 disable operation (operation enabled -> switched on)";
    case 6: return "6 shutdown (switched on -> ready to switch on)";
    case 7: return "7 disable voltage (ready to switch on -> switch on disabled)";
    case 8: return "8 shutdown (operation enabled -> ready to switch on)";
    case 9: return "9 disable voltage (operation enabled -> switch on disabled)";
    case 10: return "10 disable voltage (switched on -> switch on disabled)";
    case 11: return "11 quick stop (operation enabled -> quick stop active)";
    case 12: return "12 disable voltage (quick stop active -> switch on disabled)";
    case 15: return "15 fault reset (fault -> switch on disabled)";
    case 16: return "16 enable operation (quick stop active -> operation enabled)";
    default: return "unknown transition";
    }
}

int co_402_init(co_402_t *d, uint32_t step_timeout_us)
{
    if (d == NULL || step_timeout_us == 0u)
        return CO_ERR_ARG;
    *d = (co_402_t){.step_timeout_us = step_timeout_us, .controlword = CO_402_CW_DISABLE_VOLTAGE};
    return CO_OK;
}

/* The step from `s` towards `w`: its controlword and transition number. */
static uint16_t next_step(co_402_state_t s, co_402_state_t w, uint16_t last_cw, uint8_t *transition)
{
    *transition = 0u;
    switch (s) {
    case CO_402_SWITCH_ON_DISABLED:
        *transition = 2u;
        return CO_402_CW_SHUTDOWN;  /* every wanted state but this one is above */
    case CO_402_READY_TO_SWITCH_ON:
        if (w == CO_402_SWITCH_ON_DISABLED) {
            *transition = 7u;
            return CO_402_CW_DISABLE_VOLTAGE;
        }
        *transition = 3u;
        return CO_402_CW_SWITCH_ON;
    case CO_402_SWITCHED_ON:
        if (w == CO_402_SWITCH_ON_DISABLED) {
            *transition = 10u;
            return CO_402_CW_DISABLE_VOLTAGE;
        }
        if (w == CO_402_READY_TO_SWITCH_ON) {
            *transition = 6u;
            return CO_402_CW_SHUTDOWN;
        }
        *transition = 4u;  /* operation enabled, or quick stop (only from operation enabled) */
        return CO_402_CW_ENABLE_OPERATION;
    case CO_402_OPERATION_ENABLED:
        switch (w) {
        case CO_402_SWITCH_ON_DISABLED: *transition = 9u; return CO_402_CW_DISABLE_VOLTAGE;
        case CO_402_READY_TO_SWITCH_ON: *transition = 8u; return CO_402_CW_SHUTDOWN;
        case CO_402_SWITCHED_ON: *transition = 5u; return CO_402_CW_DISABLE_OPERATION;
        default: *transition = 11u; return CO_402_CW_QUICK_STOP;
        }
    case CO_402_QUICK_STOP_ACTIVE:
        if (w == CO_402_OPERATION_ENABLED) {
            *transition = 16u;
            return CO_402_CW_ENABLE_OPERATION;
        }
        *transition = 12u;
        return CO_402_CW_DISABLE_VOLTAGE;
    case CO_402_FAULT:
        *transition = 15u;  /* a rising edge of bit 7: low, high, low, ... */
        return (last_cw & CO_402_CW_FAULT_RESET) ? CO_402_CW_DISABLE_VOLTAGE : CO_402_CW_FAULT_RESET;
    default:  /* not ready to switch on, fault reaction active, unknown: wait */
        return CO_402_CW_DISABLE_VOLTAGE;
    }
}

/* The controlword that keeps the drive in state w. */
static uint16_t hold(co_402_state_t w)
{
    switch (w) {
    case CO_402_READY_TO_SWITCH_ON: return CO_402_CW_SHUTDOWN;
    case CO_402_SWITCHED_ON: return CO_402_CW_SWITCH_ON;
    case CO_402_OPERATION_ENABLED: return CO_402_CW_ENABLE_OPERATION;
    case CO_402_QUICK_STOP_ACTIVE: return CO_402_CW_QUICK_STOP;
    default: return CO_402_CW_DISABLE_VOLTAGE;
    }
}

int co_402_step(co_402_t *d, co_402_state_t wanted, uint16_t statusword, uint64_t now_us,
                uint16_t *controlword)
{
    if (d == NULL || controlword == NULL)
        return CO_ERR_ARG;
    switch (wanted) {
    case CO_402_SWITCH_ON_DISABLED:
    case CO_402_READY_TO_SWITCH_ON:
    case CO_402_SWITCHED_ON:
    case CO_402_OPERATION_ENABLED:
    case CO_402_QUICK_STOP_ACTIVE:
        break;
    default:
        return CO_ERR_ARG;
    }
    co_402_state_t s = co_402_state(statusword);
    if (s == wanted) {
        d->step_active = 0;
        d->controlword = hold(wanted);
        *controlword = d->controlword;
        return CO_402_REACHED;
    }
    uint8_t t;
    uint16_t cw = next_step(s, wanted, d->controlword, &t);
    if (!d->step_active || d->step_from != s || d->step_transition != t) {
        d->step_active = 1;
        d->step_from = s;
        d->step_transition = t;
        d->step_start_us = now_us;
    }
    d->controlword = cw;
    *controlword = cw;
    if (now_us > d->step_start_us && now_us - d->step_start_us > d->step_timeout_us) {
        d->failed_transition = t;
        d->failed_from = s;
        return CO_402_STEP_TIMEOUT;
    }
    return CO_402_STEPPING;
}
