# configs/canopen.yaml for the python-canopen emulators (harness/svsdp/canopen,
# tests/test_runtime_canopen.py): their EDS default PDO maps (drive TPDO2
# 0x281 carries torque and the mode display), units (velocity 0.001 rpm,
# pressure 1250 Pa a count, valves 32000 counts fully open), and a SYNC every
# cycle (the test runs the runtime at 5 ms: Python cannot hold 1 kHz).
bus:
  bitrate: {value: 1000000, unit: bit/s, note: "emulator"}
  sync_period_cycles: {value: 1, unit: "1", note: "emulator"}
  bus_load_max: {value: 0.5, unit: "1", note: "emulator"}
nodes:
  drive:
    node_id: {value: 1, unit: "1", note: "emulator"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "emulator"}
    heartbeat_consumer_time: {value: 0.35, unit: s, note: "emulator"}
    mode_of_operation: csv
    mode_fallback: pv
    velocity_unit: {value: 1.0471975511965976e-04, unit: rad/s, note: "the emulator's 0.001 rpm"}
    torque_unit: {value: 0.01, unit: N*m, note: "emulator"}
    cia402_step_timeout: {value: 0.5, unit: s, note: "emulator"}
    rpdo:
      - cob_id: 0x201
        map:
          - {index: 0x6040, subindex: 0, bits: 16}
          - {index: 0x60FF, subindex: 0, bits: 32}
    tpdo:
      - cob_id: 0x181
        map:
          - {index: 0x6041, subindex: 0, bits: 16}
          - {index: 0x606C, subindex: 0, bits: 32}
      - cob_id: 0x281
        map:
          - {index: 0x6077, subindex: 0, bits: 16}
          - {index: 0x6061, subindex: 0, bits: 8}
  position:
    node_id: {value: 2, unit: "1", note: "emulator"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "emulator"}
    heartbeat_consumer_time: {value: 0.35, unit: s, note: "emulator"}
    position_unit: {value: 1.0e-6, unit: m, note: "emulator"}
    tpdo:
      - cob_id: 0x182
        map:
          - {index: 0x6004, subindex: 0, bits: 32}
  io:
    node_id: {value: 3, unit: "1", note: "emulator"}
    heartbeat_producer_time: {value: 0.1, unit: s, note: "emulator"}
    heartbeat_consumer_time: {value: 0.35, unit: s, note: "emulator"}
    pressures:
      channel_a: {value: 1, unit: "1", note: "emulator"}
      channel_b: {value: 2, unit: "1", note: "emulator"}
      gain: {value: 1250.0, unit: Pa, note: "emulator"}
      offset: {value: 0.0, unit: Pa, note: "emulator"}
    valves:
      channel_a: {value: 1, unit: "1", note: "emulator"}
      channel_b: {value: 2, unit: "1", note: "emulator"}
      gain: {value: 32000, unit: "1", note: "emulator"}
      offset: {value: 0, unit: "1", note: "emulator"}
    tpdo:
      - cob_id: 0x183
        map:
          - {index: 0x6401, subindex: 1, bits: 16}
          - {index: 0x6401, subindex: 2, bits: 16}
    rpdo:
      - cob_id: 0x203
        map:
          - {index: 0x6411, subindex: 1, bits: 16}
          - {index: 0x6411, subindex: 2, bits: 16}
