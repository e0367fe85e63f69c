/*
 * rt_io.h - the I/O driver interface of the cyclic runtime (CANopenNode /
 * ros2_control style: the controller never knows which driver is below).
 *
 * A driver is a table of four functions and an opaque context. read_inputs
 * and write_outputs run inside the cycle: they must not block and must not
 * allocate. Faults are reported through the input flags and the counters,
 * never by stopping the cycle.
 */
#ifndef SVSDP_RT_IO_H
#define SVSDP_RT_IO_H

#include <stddef.h>
#include <stdint.h>

#include "rt_config.h"
#include "svsdp/supervisor.h"

/* Bits of rt_inputs_t.stale: which input has not arrived yet or has not
 * been refreshed within the configured timeout (io.input_timeout_periods);
 * the controller's own bits (svsdp_controller_inputs_t.stale). */
enum {
    RT_STALE_DRIVE = SVSDP_STALE_DRIVE,          /* drive feedback (speed, torque, status) */
    RT_STALE_PRESSURES = SVSDP_STALE_PRESSURES,  /* chamber pressures */
    RT_STALE_POSITION = SVSDP_STALE_POSITION     /* cylinder position */
};

/* What a driver delivers each cycle. Measurements keep their last good
 * value when no new one arrived; `stale` says which are too old. */
typedef struct {
    double x_m;              /* cylinder position */
    double pA_Pa, pB_Pa;     /* chamber pressures, gauge */
    double wm_radps;         /* motor speed */
    double torque_Nm;        /* motor torque (drive feedback) */
    unsigned drive_status;   /* drive's own status bits (SVSDP_DRIVE_ENABLED, SVSDP_DRIVE_FAULT, ...) */
    unsigned stale;          /* RT_STALE_* */
    unsigned held;           /* RT_STALE_* bits: no new frame this cycle, within the timeout */
} rt_inputs_t;

/* What the cycle commands. */
typedef struct {
    int enable;              /* drive power stage enabled (the controller's drive_enable) */
    double wm_ref_radps;     /* speed reference */
    double valve_a_cmd;      /* [0, 1] */
    double valve_b_cmd;      /* [0, 1] */
    double hold_valve_a_cmd; /* PVLH load-hold valves, [0, 1] (1 open) */
    double hold_valve_b_cmd;
    int reset_fault;         /* this cycle's request is RESET_FAULT (CANopen: the drive's fault reset) */
    int state;               /* svsdp_state_t, for the heartbeat frame */
    unsigned faults;         /* latched SVSDP_FAULT_* */
    uint32_t cycle;          /* cycle counter, for the heartbeat frame */
} rt_outputs_t;

/* Counters a driver keeps (reported in the status, never reset silently). */
typedef struct {
    uint64_t rx_frames, tx_frames;
    uint64_t unknown_id;     /* frames with an ID the DBC does not define */
    uint64_t wrong_dlc;      /* known ID, wrong length */
    uint64_t out_of_range;   /* a signal outside its DBC range */
    uint64_t malformed;      /* transport-level garbage (e.g. a bad SLCAN line) */
    uint64_t overflow;       /* receive buffer overflow / dropped bytes */
    uint64_t tx_errors;      /* a frame that could not be sent this cycle */
    uint64_t timeouts;       /* input timeouts (a stale input appeared) */
} rt_io_counters_t;

typedef struct {
    const char *name;
    /* Open with the runtime configuration and the device (the part after
     * the colon of --io, may be empty). 0 or -1 with a message in err. */
    int (*open)(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t err_size);
    /* Non-blocking: drain what arrived, update *in (now_ns is CLOCK_MONOTONIC). */
    void (*read_inputs)(void *ctx, int64_t now_ns, rt_inputs_t *in);
    /* Non-blocking: send this cycle's commands (and the sim steps its plant). */
    void (*write_outputs)(void *ctx, int64_t now_ns, const rt_outputs_t *out);
    /* Counters so far. */
    void (*counters)(void *ctx, rt_io_counters_t *out);
    void (*close)(void *ctx);
    /* Optional (NULL): the driver's own state in one line (any thread;
     * the CANopen start-up phase and the nodes it misses). */
    void (*status)(void *ctx, char *buf, size_t n);
} rt_io_driver_t;

extern const rt_io_driver_t rt_io_slcan;
extern const rt_io_driver_t rt_io_socketcan;
/* CANopen (rt_io_canopen.c): --io canopen:slcan:DEV | canopen:socketcan:IF,
 * the node set of rt_config_t.canopen_path (--canopen FILE). */
extern const rt_io_driver_t rt_io_canopen;

/* The sim driver (the plant simulator in-process) is in the shared object
 * RT_IO_SIM_LIBRARY, found in ../lib beside the runtime's binary or at
 * $SVSDP_IO_SIM, and loaded only for --io sim: the runtime itself links no
 * simulator. NULL with a message in err when it cannot be loaded. */
#define RT_IO_SIM_LIBRARY "svsdp-io-sim.so"
const rt_io_driver_t *rt_io_sim_load(char *err, size_t n);
/* Defined in the shared object. */
extern const rt_io_driver_t rt_io_sim;

#endif
