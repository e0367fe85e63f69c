# The CANopen bus of the real rig (the coming `--io canopen:slcan:DEVICE` /
# `--io canopen:socketcan:IFACE` driver; docs/canopen.md): the bus, the
# nodes, their heartbeats and their PDO maps.
#
# Loaded by runtime/src/rt_canopen_config.c with the project's document
# reader (hosted/): every key below is required (but nodes.io.pvlh,
# nodes.*.pdo_mapping and the PDOs' transmission_type), unknown keys are
# errors, every number but the PDO tables' is a quantity
# {value, unit, note} whose unit must be exactly the one shown here.
# Check a file with
#   build/bin/svsdp-runtime [--config configs/runtime.yaml] --check-canopen configs/canopen.yaml
# which prints the node set and the bus load (cycle.period comes from the
# runtime configuration).
#
# The node set assumed here (plausible defaults, not a measured rig):
#   node 1  the servo drive of the pump motor, CiA 402, cyclic synchronous
#           velocity (csv), profile velocity (pv) as the fallback;
#   node 2  a linear position encoder, CiA 406;
#   node 3  an analog I/O module, CiA 401: the two chamber pressure
#           transmitters on its inputs, the two valve setpoints (and, with
#           the load-hold concept pvlh, the two hold valves) on its outputs.
# All PDOs are synchronous (transmission type 1): every SYNC the nodes send
# their TPDOs and the master its RPDOs. COB-IDs are CiA 301's pre-defined
# connection set (TPDO1 0x180 + node, RPDO1 0x200 + node); any COB-ID in
# 0x181..0x57F no other PDO (of either direction) uses is allowed (NMT 0,
# SYNC 0x80, EMCY 0x80 + id, SDO 0x580/0x600 + id, heartbeat 0x700 + id lie
# outside).
#
# At start-up the runtime writes every PDO listed here over SDO (CiA 301's
# order: COB-ID not valid, mapping count 0, the entries, the count, the
# transmission type, COB-ID valid); the list's n-th PDO is the node's
# PDO n (0x1400+n-1 / 0x1600+n-1 for RPDOs, 0x1800+n-1 / 0x1A00+n-1 for
# TPDOs). Per node `pdo_mapping`: `write` (the default) writes the mapping
# and, where the node refuses a mapping write (SDO abort), reads it back
# instead; `fixed` only reads it back. A mapping read back must equal the
# one here, else the start-up fails naming node, PDO, found and expected.
# The node's PDOs 1..4 not listed here are set not valid (COB-ID bit 31).
# Per PDO `transmission_type` (default 1): TPDOs 1 (every SYNC: the
# driver's freshness check counts on it), RPDOs 0..240 (applied at the next
# SYNC) or 254/255 (applied on reception).
#
# PDO maps: lists of {index, subindex, bits} in frame order (objects
# 0x1600.. / 0x1A00.. of the node, CiA 301 7.4.7.1); each PDO at most 64
# bits, each object one the driver knows for that profile with its size:
#   drive RPDO: 0x6040:0 controlword 16, 0x60FF:0 target velocity 32, 0x6060:0 modes of operation 8
#   drive TPDO: 0x6041:0 statusword 16, 0x606C:0 velocity actual 32, 0x6077:0 torque actual 16,
#               0x6061:0 modes of operation display 8
#   position TPDO: 0x6004:0 position value 32 (CiA 406)
#   io TPDO: 0x6401:channel analog input 16 (CiA 401), for pressures.channel_a / _b
#   io RPDO: 0x6411:channel analog output 16 (CiA 401), for valves (and pvlh) channel_a / _b
# Required somewhere: statusword, velocity actual, controlword, target
# velocity, position value, both pressures, both valve setpoints (and both
# hold valves with pvlh).

bus:
  bitrate: {value: 1000000, unit: bit/s, note: "CAN bitrate; one of 10k 20k 50k 100k 125k 250k 500k 800k 1M (SLCAN Sn)"}
  sync_period_cycles: {value: 2, unit: "1", note: "SYNC (COB-ID 0x80, no counter) every this many cycle.period; 2 x 1 ms: the PDO set below needs about 0.30 of 1 Mbit/s (worst-case stuffing); every 1 ms it would need 0.59, above bus_load_max"}
  bus_load_max: {value: 0.5, unit: "1", note: "the configured PDOs + SYNC + heartbeats may use at most this fraction of the bitrate (worst-case bit stuffing); room for SDO, EMCY and NMT traffic"}

nodes:
  drive:
    node_id: {value: 1, unit: "1", note: "CiA 402 servo drive of the pump motor; 1..127, distinct"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "written to the drive's 0x1017 (ms) at start-up"}
    heartbeat_consumer_time: {value: 0.25, unit: s, note: "the master's consumer time for this node (> producer time: 2.5 heartbeats)"}
    mode_of_operation: csv         # csv: cyclic synchronous velocity (9); pv: profile velocity (3); written to 0x6060
    mode_fallback: pv              # when 0x6060 is refused or 0x6061 does not show the first: csv | pv
    pdo_mapping: write             # write | fixed: the drive's PDO mapping written over SDO, or only read back
    velocity_unit: {value: 0.010471975511965976, unit: rad/s, note: "rad/s per unit of 0x606C / 0x60FF; vendor-specific (assumed 0.1 rpm: 2*pi/600)"}
    torque_unit: {value: 0.01, unit: N*m, note: "N*m per unit of 0x6077 (per mille of the rated torque 0x6076; assumed 10 N*m rated)"}
    cia402_step_timeout: {value: 0.5, unit: s, note: "longest wait for one CiA 402 power state transition (co_402_t.step_timeout_us)"}
    rpdo:
      - cob_id: 0x201              # RPDO1 of node 1
        transmission_type: 1       # synchronous: applied at the next SYNC
        map:
          - {index: 0x6040, subindex: 0, bits: 16}   # controlword
          - {index: 0x60FF, subindex: 0, bits: 32}   # target velocity (velocity_unit)
    tpdo:
      - cob_id: 0x181              # TPDO1 of node 1
        transmission_type: 1       # synchronous, every SYNC
        map:
          - {index: 0x6041, subindex: 0, bits: 16}   # statusword
          - {index: 0x606C, subindex: 0, bits: 32}   # velocity actual value (velocity_unit)
          - {index: 0x6077, subindex: 0, bits: 16}   # torque actual value (torque_unit)
  position:
    node_id: {value: 2, unit: "1", note: "CiA 406 linear encoder on the cylinder; 1..127, distinct"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "0x1017 of the encoder"}
    heartbeat_consumer_time: {value: 0.25, unit: s, note: "> producer time"}
    position_unit: {value: 1.0e-6, unit: m, note: "m per count of 0x6004 (assumed 1 um resolution, 0x6005)"}
    pdo_mapping: write
    tpdo:
      - cob_id: 0x182              # TPDO1 of node 2
        transmission_type: 1
        map:
          - {index: 0x6004, subindex: 0, bits: 32}   # position value (position_unit)
  io:
    node_id: {value: 3, unit: "1", note: "CiA 401 analog I/O module; 1..127, distinct"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "0x1017 of the module"}
    heartbeat_consumer_time: {value: 0.25, unit: s, note: "> producer time"}
    pressures:
      channel_a: {value: 1, unit: "1", note: "analog input (0x6401 subindex) of the chamber A transmitter"}
      channel_b: {value: 2, unit: "1", note: "analog input (0x6401 subindex) of the chamber B transmitter"}
      gain: {value: 1220.7403790398877, unit: Pa, note: "Pa per count: p = gain * raw + offset; assumed 0..400 bar transmitters on 0..10 V = 0..32767 (400e5/32767)"}
      offset: {value: 0.0, unit: Pa, note: "gauge pressure at raw 0"}
    valves:
      channel_a: {value: 1, unit: "1", note: "analog output (0x6411 subindex) of valve A's setpoint"}
      channel_b: {value: 2, unit: "1", note: "analog output (0x6411 subindex) of valve B's setpoint"}
      gain: {value: 32767, unit: "1", note: "counts per unit command: raw = gain * cmd + offset, cmd in [0, 1]; assumed 0..10 V = 0..32767"}
      offset: {value: 0, unit: "1", note: "raw value at command 0"}
    pdo_mapping: write
    # With plant load_hold.concept pvlh: the two load-hold valves on two more
    # outputs (then map 0x6411:3 and 0x6411:4 in the RPDO too):
    # pvlh:
    #   channel_a: {value: 3, unit: "1", note: "analog output of hold valve A"}
    #   channel_b: {value: 4, unit: "1", note: "analog output of hold valve B"}
    #   gain: {value: 32767, unit: "1", note: "raw = gain * cmd + offset, cmd in [0, 1] (1 open)"}
    #   offset: {value: 0, unit: "1", note: "raw value at command 0"}
    tpdo:
      - cob_id: 0x183              # TPDO1 of node 3
        transmission_type: 1
        map:
          - {index: 0x6401, subindex: 1, bits: 16}   # pressure A (pressures.channel_a)
          - {index: 0x6401, subindex: 2, bits: 16}   # pressure B (pressures.channel_b)
    rpdo:
      - cob_id: 0x203              # RPDO1 of node 3
        transmission_type: 1
        map:
          - {index: 0x6411, subindex: 1, bits: 16}   # valve A setpoint (valves.channel_a)
          - {index: 0x6411, subindex: 2, bits: 16}   # valve B setpoint (valves.channel_b)
