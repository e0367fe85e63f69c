/*
 * rt_can_frames.h - the runtime's CAN frames (configs/svsdp.dbc) mapped to
 * and from rt_outputs_t / rt_inputs_t, with the code cantools generates from
 * the DBC (build/gen/svsdp_dbc.h) doing all packing, scaling and range
 * checks. Shared by the SLCAN and the SocketCAN transports.
 *
 * Receive: every frame is checked before it may touch rt_inputs_t: a known
 * input ID, the exact DBC length, every signal inside its DBC range. A frame
 * that fails is counted (unknown_id, wrong_dlc, out_of_range) and dropped
 * whole; the inputs keep their last good values. Each input (drive
 * feedback, pressures, position) has a freshness time stamp; rt_can_update_
 * stale sets its RT_STALE_* bit while it was never received, or once it is
 * older than input_timeout_periods * period_s and input_timeout_periods
 * cycles (calls of rt_can_update_stale) have passed without it: a cycle that
 * came late (the machine stalled the runtime) does not make an input stale
 * that answers the runtime's own frames, as a SYNC-driven or lock-step peer
 * does. One timeout is counted each time an input goes stale (for an input
 * never received: the timeout measured from the first update). An input
 * without a frame this cycle but not stale is `held` (its value is the last
 * frame's).
 *
 * Transmit: DriveCommand and ValveCommand every cycle, RuntimeStatus and
 * HoldValveCommand every Nth cycle (N = the frame's DBC cycle time /
 * period_s, rounded, at least 1: every 10th cycle at 1 ms). RuntimeStatus
 * goes in the cycles 0 mod N, HoldValveCommand in the cycles N/2 mod N
 * (integer division: 5 mod 10 at 1 ms), so that the two 10 ms frames do not
 * share a cycle. A command value that is not finite or outside its DBC
 * range is counted (out_of_range) and replaced by the safe value: drive
 * disabled with speed reference 0, valve command 0, load-hold valve command
 * 0 (closed: the load stays clamped).
 *
 * No allocation, no system call, O(1) per frame.
 */
#ifndef SVSDP_RT_CAN_FRAMES_H
#define SVSDP_RT_CAN_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#include "rt_config.h"
#include "rt_io.h"

/* Flags in rt_can_frame_t.id, the values of Linux's CAN_EFF_FLAG and
 * CAN_RTR_FLAG, so that the id is a struct can_frame can_id. */
#define RT_CAN_EFF_FLAG 0x80000000u   /* extended (29-bit) identifier */
#define RT_CAN_RTR_FLAG 0x40000000u   /* remote transmission request */
#define RT_CAN_SFF_MASK 0x000007FFu
#define RT_CAN_EFF_MASK 0x1FFFFFFFu
#define RT_CAN_MAX_DLEN 8

/* One classic CAN frame as both transports exchange it. */
typedef struct {
    uint32_t id;                    /* identifier | RT_CAN_*_FLAG */
    uint8_t dlc;                    /* 0..8 */
    uint8_t data[RT_CAN_MAX_DLEN];  /* dlc bytes used, the rest 0 */
} rt_can_frame_t;

/* Frames a cycle sends at most (DriveCommand, ValveCommand, RuntimeStatus,
 * HoldValveCommand: all four when the period reaches the 10 ms cycles). */
#define RT_CAN_TX_MAX 4

/* The inputs, index into the freshness arrays; bit (1 << i) is RT_STALE_*. */
enum { RT_CAN_IN_DRIVE = 0, RT_CAN_IN_PRESSURES = 1, RT_CAN_IN_POSITION = 2, RT_CAN_IN_COUNT = 3 };

typedef enum {
    RT_CAN_RX_ACCEPTED = 0,      /* decoded into rt_inputs_t */
    RT_CAN_RX_NOT_INPUT = 1,     /* a DBC frame the runtime sends itself (another master on the
                                    bus?): ignored, counted in rt_can_map_t.not_input only */
    RT_CAN_RX_UNKNOWN_ID = 2,    /* not in the DBC, or extended, or a remote frame */
    RT_CAN_RX_WRONG_DLC = 3,     /* known input ID, length other than the DBC's */
    RT_CAN_RX_OUT_OF_RANGE = 4   /* a signal outside its DBC range */
} rt_can_rx_result_t;

typedef struct {
    int64_t timeout_ns;          /* input_timeout_periods * period_s */
    uint32_t status_every;       /* RuntimeStatus every Nth cycle (cycle % N == 0) */
    uint32_t hold_every;         /* HoldValveCommand every Nth cycle ... */
    uint32_t hold_phase;         /* ... when cycle % N == hold_phase (N / 2) */
    int started;                 /* the first rt_can_update_stale set start_ns */
    int64_t start_ns;
    int64_t last_ns[RT_CAN_IN_COUNT];  /* time of the last accepted frame */
    uint32_t missed[RT_CAN_IN_COUNT];  /* cycles since it (saturating) */
    uint32_t timeout_periods;    /* input_timeout_periods */
    unsigned received;           /* RT_STALE_* bits: accepted at least once */
    unsigned timed_out;          /* RT_STALE_* bits: timeout counted, not refreshed since */
    uint8_t drive_counter;       /* DriveCommand alive counter */
    uint8_t status_counter;      /* RuntimeStatus alive counter */
    uint64_t not_input;          /* RT_CAN_RX_NOT_INPUT frames */
    /* one LSB and the offset of the transmitted scaled signals (from the
     * generated decode functions, for round-to-nearest encoding) */
    double speed_ref_lsb, valve_a_lsb, valve_b_lsb, hold_valve_a_lsb, hold_valve_b_lsb;
} rt_can_map_t;

/* From cfg->period_s (> 0) and cfg->input_timeout_periods (>= 1).
 * 0, or -1 with a message in err. */
int rt_can_map_init(rt_can_map_t *m, const rt_config_t *cfg, char *err, size_t err_size);

/* The same from the two numbers (what rt_can_map_init reads from cfg). */
int rt_can_map_init_params(rt_can_map_t *m, double period_s, int input_timeout_periods,
                           char *err, size_t err_size);

/* Check one received frame and, when it passes, decode it into *in and
 * refresh that input's time stamp (now_ns). Counts rejections in *c
 * (not rx_frames: that is the transport's). */
rt_can_rx_result_t rt_can_decode_frame(rt_can_map_t *m, const rt_can_frame_t *f, int64_t now_ns,
                                       rt_inputs_t *in, rt_io_counters_t *c);

/* Set in->stale from the time stamps (after the cycle's frames were
 * decoded); counts appearing timeouts in c->timeouts. */
void rt_can_update_stale(rt_can_map_t *m, int64_t now_ns, rt_inputs_t *in, rt_io_counters_t *c);

/* This cycle's frames into frames[0..n-1], in the order DriveCommand,
 * ValveCommand, RuntimeStatus (when due), HoldValveCommand (when due);
 * returns n (2 to RT_CAN_TX_MAX). */
size_t rt_can_encode_outputs(rt_can_map_t *m, const rt_outputs_t *out,
                             rt_can_frame_t frames[RT_CAN_TX_MAX], rt_io_counters_t *c);

#endif
