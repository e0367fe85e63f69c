/*
 * rt_can_frames.c - rt_outputs_t / rt_inputs_t <-> the DBC frames, through
 * the functions cantools generates from configs/svsdp.dbc (no hand-written
 * bit packing or scaling here). See rt_can_frames.h.
 */
#include "rt_can_frames.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "svsdp_dbc.h"

_Static_assert(RT_STALE_DRIVE == 1u << RT_CAN_IN_DRIVE, "stale bit of the drive input");
_Static_assert(RT_STALE_PRESSURES == 1u << RT_CAN_IN_PRESSURES, "stale bit of the pressures");
_Static_assert(RT_STALE_POSITION == 1u << RT_CAN_IN_POSITION, "stale bit of the position");
_Static_assert(SVSDP_DBC_RUNTIME_STATUS_LENGTH <= RT_CAN_MAX_DLEN, "classic CAN frames only");
_Static_assert(SVSDP_DBC_HOLD_VALVE_COMMAND_LENGTH <= RT_CAN_MAX_DLEN, "classic CAN frames only");

/* Every Nth cycle for a frame with the DBC cycle time cycle_ms. */
static uint32_t every_nth(double cycle_ms, double period_s)
{
    double every = round(cycle_ms * 1e-3 / period_s);
    return every < 1.0 ? 1u : (every > 1e6 ? 1000000u : (uint32_t)every);
}

int rt_can_map_init_params(rt_can_map_t *m, double period_s, int input_timeout_periods,
                           char *err, size_t err_size)
{
    memset(m, 0, sizeof *m);
    /* the configuration's own ranges (rt_config.h): the loader checked them
     * with the file and the key; this guards the test tools that call here */
    if (!(isfinite(period_s) && period_s >= RT_PERIOD_MIN_S && period_s <= RT_PERIOD_MAX_S)) {
        snprintf(err, err_size, "can: period %g s: expected [%g, %g] s (cycle.period)", period_s,
                 RT_PERIOD_MIN_S, RT_PERIOD_MAX_S);
        return -1;
    }
    if (input_timeout_periods < 1 || input_timeout_periods > RT_INPUT_TIMEOUT_PERIODS_MAX) {
        snprintf(err, err_size, "can: input timeout of %d periods: expected 1 .. %d (io.input_timeout_periods)",
                 input_timeout_periods, RT_INPUT_TIMEOUT_PERIODS_MAX);
        return -1;
    }
    m->timeout_ns = (int64_t)llround((double)input_timeout_periods * period_s * 1e9);
    m->timeout_periods = (uint32_t)input_timeout_periods;
    m->status_every = every_nth((double)SVSDP_DBC_RUNTIME_STATUS_CYCLE_TIME_MS, period_s);
    m->hold_every = every_nth((double)SVSDP_DBC_HOLD_VALVE_COMMAND_CYCLE_TIME_MS, period_s);
    m->hold_phase = m->hold_every / 2u;
    m->speed_ref_lsb = svsdp_dbc_drive_command_speed_ref_decode(1) - svsdp_dbc_drive_command_speed_ref_decode(0);
    m->valve_a_lsb = svsdp_dbc_valve_command_valve_a_decode(1) - svsdp_dbc_valve_command_valve_a_decode(0);
    m->valve_b_lsb = svsdp_dbc_valve_command_valve_b_decode(1) - svsdp_dbc_valve_command_valve_b_decode(0);
    m->hold_valve_a_lsb = svsdp_dbc_hold_valve_command_hold_valve_a_decode(1) -
                          svsdp_dbc_hold_valve_command_hold_valve_a_decode(0);
    m->hold_valve_b_lsb = svsdp_dbc_hold_valve_command_hold_valve_b_decode(1) -
                          svsdp_dbc_hold_valve_command_hold_valve_b_decode(0);
    return 0;
}

int rt_can_map_init(rt_can_map_t *m, const rt_config_t *cfg, char *err, size_t err_size)
{
    return rt_can_map_init_params(m, cfg->period_s, cfg->input_timeout_periods, err, err_size);
}

/* The generated encoders truncate toward zero; half an LSB away from the
 * offset makes that round to nearest. */
static double to_nearest(double v, double offset, double lsb)
{
    return v >= offset ? v + 0.5 * lsb : v - 0.5 * lsb;
}

static void accept(rt_can_map_t *m, int input, int64_t now_ns)
{
    unsigned bit = 1u << input;
    m->last_ns[input] = now_ns;
    m->missed[input] = 0;
    m->received |= bit;
    m->timed_out &= ~bit;
}

static rt_can_rx_result_t reject(rt_can_rx_result_t why, rt_io_counters_t *c)
{
    switch (why) {
    case RT_CAN_RX_UNKNOWN_ID: c->unknown_id++; break;
    case RT_CAN_RX_WRONG_DLC: c->wrong_dlc++; break;
    case RT_CAN_RX_OUT_OF_RANGE: c->out_of_range++; break;
    default: break;
    }
    return why;
}

static rt_can_rx_result_t decode_drive_feedback(rt_can_map_t *m, const rt_can_frame_t *f, int64_t now_ns,
                                                rt_inputs_t *in, rt_io_counters_t *c)
{
    struct svsdp_dbc_drive_feedback_t msg;
    if (f->dlc != SVSDP_DBC_DRIVE_FEEDBACK_LENGTH ||
        svsdp_dbc_drive_feedback_unpack(&msg, f->data, f->dlc) != 0)
        return reject(RT_CAN_RX_WRONG_DLC, c);
    if (!svsdp_dbc_drive_feedback_speed_is_in_range(msg.speed) ||
        !svsdp_dbc_drive_feedback_torque_is_in_range(msg.torque) ||
        !svsdp_dbc_drive_feedback_status_is_in_range(msg.status))
        return reject(RT_CAN_RX_OUT_OF_RANGE, c);
    in->wm_radps = svsdp_dbc_drive_feedback_speed_decode(msg.speed);
    in->torque_Nm = svsdp_dbc_drive_feedback_torque_decode(msg.torque);
    in->drive_status = (unsigned)svsdp_dbc_drive_feedback_status_decode(msg.status);
    accept(m, RT_CAN_IN_DRIVE, now_ns);
    return RT_CAN_RX_ACCEPTED;
}

static rt_can_rx_result_t decode_pressures(rt_can_map_t *m, const rt_can_frame_t *f, int64_t now_ns,
                                           rt_inputs_t *in, rt_io_counters_t *c)
{
    struct svsdp_dbc_chamber_pressures_t msg;
    if (f->dlc != SVSDP_DBC_CHAMBER_PRESSURES_LENGTH ||
        svsdp_dbc_chamber_pressures_unpack(&msg, f->data, f->dlc) != 0)
        return reject(RT_CAN_RX_WRONG_DLC, c);
    if (!svsdp_dbc_chamber_pressures_pressure_a_is_in_range(msg.pressure_a) ||
        !svsdp_dbc_chamber_pressures_pressure_b_is_in_range(msg.pressure_b))
        return reject(RT_CAN_RX_OUT_OF_RANGE, c);
    in->pA_Pa = svsdp_dbc_chamber_pressures_pressure_a_decode(msg.pressure_a);
    in->pB_Pa = svsdp_dbc_chamber_pressures_pressure_b_decode(msg.pressure_b);
    accept(m, RT_CAN_IN_PRESSURES, now_ns);
    return RT_CAN_RX_ACCEPTED;
}

static rt_can_rx_result_t decode_position(rt_can_map_t *m, const rt_can_frame_t *f, int64_t now_ns,
                                          rt_inputs_t *in, rt_io_counters_t *c)
{
    struct svsdp_dbc_position_t msg;
    if (f->dlc != SVSDP_DBC_POSITION_LENGTH ||
        svsdp_dbc_position_unpack(&msg, f->data, f->dlc) != 0)
        return reject(RT_CAN_RX_WRONG_DLC, c);
    if (!svsdp_dbc_position_position_is_in_range(msg.position))
        return reject(RT_CAN_RX_OUT_OF_RANGE, c);
    in->x_m = svsdp_dbc_position_position_decode(msg.position);
    accept(m, RT_CAN_IN_POSITION, now_ns);
    return RT_CAN_RX_ACCEPTED;
}

rt_can_rx_result_t rt_can_decode_frame(rt_can_map_t *m, const rt_can_frame_t *f, int64_t now_ns,
                                       rt_inputs_t *in, rt_io_counters_t *c)
{
    /* the DBC has standard data frames only; each decoder wants its exact
     * length before it unpacks (so a dlc above 8 is a wrong DLC) */
    if ((f->id & (RT_CAN_EFF_FLAG | RT_CAN_RTR_FLAG)) != 0)
        return reject(RT_CAN_RX_UNKNOWN_ID, c);
    switch (f->id) {
    case SVSDP_DBC_DRIVE_FEEDBACK_FRAME_ID:
        return decode_drive_feedback(m, f, now_ns, in, c);
    case SVSDP_DBC_CHAMBER_PRESSURES_FRAME_ID:
        return decode_pressures(m, f, now_ns, in, c);
    case SVSDP_DBC_POSITION_FRAME_ID:
        return decode_position(m, f, now_ns, in, c);
    case SVSDP_DBC_DRIVE_COMMAND_FRAME_ID:
    case SVSDP_DBC_VALVE_COMMAND_FRAME_ID:
    case SVSDP_DBC_RUNTIME_STATUS_FRAME_ID:
    case SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID:
        m->not_input++;
        return RT_CAN_RX_NOT_INPUT;
    default:
        return reject(RT_CAN_RX_UNKNOWN_ID, c);
    }
}

void rt_can_update_stale(rt_can_map_t *m, int64_t now_ns, rt_inputs_t *in, rt_io_counters_t *c)
{
    if (!m->started) {
        m->started = 1;
        m->start_ns = now_ns;
    }
    unsigned stale = 0, held = 0;
    for (int i = 0; i < RT_CAN_IN_COUNT; i++) {
        unsigned bit = 1u << i;
        int64_t since = (m->received & bit) ? m->last_ns[i] : m->start_ns;
        /* too old, and not only because this cycle came late: a peer that
         * answers our frames (SYNC-like, lock-step) cannot be fresher than
         * our last cycle, so the cycles without its frame count too */
        if (m->missed[i] < UINT32_MAX)
            m->missed[i]++;
        int over = now_ns - since > m->timeout_ns && m->missed[i] > m->timeout_periods;
        if (!(m->received & bit) || over)
            stale |= bit;
        else if (m->missed[i] > 1)
            held |= bit;            /* no frame this cycle: the last one's value */
        if (over && !(m->timed_out & bit)) {
            m->timed_out |= bit;
            c->timeouts++;
        }
    }
    in->stale = stale;
    in->held = held;
}

static void put(rt_can_frame_t *f, uint32_t id, int packed)
{
    f->id = id;
    /* pack returns the length; it cannot fail with an 8-byte buffer */
    f->dlc = packed > 0 && packed <= RT_CAN_MAX_DLEN ? (uint8_t)packed : 0;
}

static void encode_drive_command(rt_can_map_t *m, const rt_outputs_t *out, rt_can_frame_t *f,
                                 rt_io_counters_t *c)
{
    struct svsdp_dbc_drive_command_t msg;
    svsdp_dbc_drive_command_init(&msg);
    double speed = out->wm_ref_radps;
    int enable = out->enable != 0;
    if (!svsdp_dbc_drive_command_speed_ref_is_in_phys_range(speed)) {
        c->out_of_range++;
        speed = 0.0;
        enable = 0;
    }
    msg.enable = svsdp_dbc_drive_command_enable_encode(enable ? 1.0 : 0.0);
    msg.counter = svsdp_dbc_drive_command_counter_encode((double)m->drive_counter);
    msg.speed_ref = svsdp_dbc_drive_command_speed_ref_encode(
        to_nearest(speed, svsdp_dbc_drive_command_speed_ref_decode(0), m->speed_ref_lsb));
    if (!svsdp_dbc_drive_command_speed_ref_is_in_range(msg.speed_ref)) { /* cannot happen */
        msg.speed_ref = svsdp_dbc_drive_command_speed_ref_encode(0.0);
        msg.enable = svsdp_dbc_drive_command_enable_encode(0.0);
    }
    m->drive_counter = (uint8_t)((m->drive_counter + 1u) % 16u);
    memset(f->data, 0, sizeof f->data);
    put(f, SVSDP_DBC_DRIVE_COMMAND_FRAME_ID, svsdp_dbc_drive_command_pack(f->data, &msg, sizeof f->data));
}

/* A 16-bit valve command signal through its cantools-generated functions. */
typedef struct {
    uint16_t (*encode)(double value);
    double (*decode)(uint16_t value);
    bool (*in_range)(uint16_t value);
    bool (*in_phys_range)(double value);
} valve_signal_t;

#define VALVE_SIGNAL(prefix) {prefix##_encode, prefix##_decode, prefix##_is_in_range, prefix##_is_in_phys_range}
static const valve_signal_t valve_a = VALVE_SIGNAL(svsdp_dbc_valve_command_valve_a);
static const valve_signal_t valve_b = VALVE_SIGNAL(svsdp_dbc_valve_command_valve_b);
static const valve_signal_t hold_valve_a = VALVE_SIGNAL(svsdp_dbc_hold_valve_command_hold_valve_a);
static const valve_signal_t hold_valve_b = VALVE_SIGNAL(svsdp_dbc_hold_valve_command_hold_valve_b);
#undef VALVE_SIGNAL

/* A valve command not finite or outside its DBC range is counted and sent
 * as 0: closed (a proportional valve shut, a load-hold valve clamping). */
static uint16_t encode_valve(const valve_signal_t *sig, double cmd, double lsb, rt_io_counters_t *c)
{
    if (!sig->in_phys_range(cmd)) {
        c->out_of_range++;
        cmd = 0.0;
    }
    uint16_t raw = sig->encode(to_nearest(cmd, sig->decode(0), lsb));
    return sig->in_range(raw) ? raw : sig->encode(0.0);
}

static void encode_valve_command(rt_can_map_t *m, const rt_outputs_t *out, rt_can_frame_t *f,
                                 rt_io_counters_t *c)
{
    struct svsdp_dbc_valve_command_t msg;
    svsdp_dbc_valve_command_init(&msg);
    msg.valve_a = encode_valve(&valve_a, out->valve_a_cmd, m->valve_a_lsb, c);
    msg.valve_b = encode_valve(&valve_b, out->valve_b_cmd, m->valve_b_lsb, c);
    memset(f->data, 0, sizeof f->data);
    put(f, SVSDP_DBC_VALVE_COMMAND_FRAME_ID, svsdp_dbc_valve_command_pack(f->data, &msg, sizeof f->data));
}

static void encode_hold_valve_command(rt_can_map_t *m, const rt_outputs_t *out, rt_can_frame_t *f,
                                      rt_io_counters_t *c)
{
    struct svsdp_dbc_hold_valve_command_t msg;
    svsdp_dbc_hold_valve_command_init(&msg);
    msg.hold_valve_a = encode_valve(&hold_valve_a, out->hold_valve_a_cmd, m->hold_valve_a_lsb, c);
    msg.hold_valve_b = encode_valve(&hold_valve_b, out->hold_valve_b_cmd, m->hold_valve_b_lsb, c);
    memset(f->data, 0, sizeof f->data);
    put(f, SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID,
        svsdp_dbc_hold_valve_command_pack(f->data, &msg, sizeof f->data));
}

static void encode_runtime_status(rt_can_map_t *m, const rt_outputs_t *out, rt_can_frame_t *f,
                                  rt_io_counters_t *c)
{
    struct svsdp_dbc_runtime_status_t msg;
    svsdp_dbc_runtime_status_init(&msg);
    double state = (double)out->state;
    if (!svsdp_dbc_runtime_status_state_is_in_phys_range(state)) {
        c->out_of_range++;
        state = (double)SVSDP_DBC_RUNTIME_STATUS_STATE_FAULT_CHOICE;
    }
    double faults = (double)out->faults;
    if (!svsdp_dbc_runtime_status_faults_is_in_phys_range(faults)) {
        c->out_of_range++;
        faults = svsdp_dbc_runtime_status_faults_decode(UINT16_MAX); /* saturate: never hide a fault */
    }
    msg.state = svsdp_dbc_runtime_status_state_encode(state);
    msg.faults = svsdp_dbc_runtime_status_faults_encode(faults);
    msg.cycle = svsdp_dbc_runtime_status_cycle_encode((double)out->cycle);
    msg.counter = svsdp_dbc_runtime_status_counter_encode((double)m->status_counter);
    m->status_counter = (uint8_t)((m->status_counter + 1u) % 16u);
    memset(f->data, 0, sizeof f->data);
    put(f, SVSDP_DBC_RUNTIME_STATUS_FRAME_ID, svsdp_dbc_runtime_status_pack(f->data, &msg, sizeof f->data));
}

size_t rt_can_encode_outputs(rt_can_map_t *m, const rt_outputs_t *out,
                             rt_can_frame_t frames[RT_CAN_TX_MAX], rt_io_counters_t *c)
{
    size_t n = 0;
    encode_drive_command(m, out, &frames[n++], c);
    encode_valve_command(m, out, &frames[n++], c);
    if (m->status_every > 0 && out->cycle % m->status_every == 0)
        encode_runtime_status(m, out, &frames[n++], c);
    if (m->hold_every > 0 && out->cycle % m->hold_every == m->hold_phase)
        encode_hold_valve_command(m, out, &frames[n++], c);
    return n;
}
