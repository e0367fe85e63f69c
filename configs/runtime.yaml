# The cyclic runtime (build/bin/svsdp-runtime): cycle, real time, I/O, the
# simulated plant, the controller's files, DDS and the built-in program that
# `make run` executes (paper fig. 9: the program of
# configs/scenarios/fig9-tracking.yaml).
#
# Loaded by runtime/src/rt_config.c against a schema: every key below is
# required, unknown keys are errors, every number is a quantity
# {value, unit, note} whose unit must be exactly the one shown here.
# Relative paths are resolved against the folder of this file.
# Command-line options (--duration, --io) override the values here.

cycle:
  period: {value: 1.0e-3, unit: s, note: "control period; (0, 0.1] s"}
  overrun_policy: skip              # skip: drop the missed cycles; fault: fault after overrun_fault_count in a row
  overrun_fault_count: {value: 3, unit: "1", note: "consecutive overruns that fault (policy fault); >= 1"}
  duration: {value: 17.5, unit: s, note: "run time; 0 = until stopped (SIGINT/SIGTERM); 17.5 s covers fig. 9"}
  stop_time: {value: 0.5, unit: s, note: "the stop at exit is a QUICK_STOP (STOP 1: quick-stop deceleration, then disabled); a DISABLE (STOP 0) follows when it has not ended within this time; > 0"}
  progress_period: {value: 1.0, unit: s, note: "period of the progress line on stdout; 0 = none"}

realtime:
  sched_priority: {value: 80, unit: "1", note: "SCHED_FIFO priority 1..99; 0 = do not ask for real-time scheduling"}
  lock_memory: true                 # mlockall(MCL_CURRENT | MCL_FUTURE)
  cpu: {value: -1, unit: "1", note: "CPU the cyclic thread is pinned to; -1 = any"}
  required: false                   # true: exit 2 when the priority, memory lock or CPU is refused

io:
  default: sim                      # sim | slcan:DEVICE | socketcan:IFACE (--io overrides)
  input_timeout_periods: {value: 3, unit: "1", note: "an input is stale after this many periods without a frame; 1 .. 100000"}
  enable_wait: {value: 0.5, unit: s, note: "an ENABLE before every input is fresh waits this long, then is refused INPUTS_NOT_READY; 0 = refused at once"}
  can_bitrate: {value: 1000000, unit: bit/s, note: "CAN bitrate (SLCAN: 10k 20k 50k 100k 125k 250k 500k 800k 1M)"}
  dbc: svsdp.dbc                    # the CAN database the frames are coded with

sim:
  plant: plant.yaml                 # parameters of the simulated plant (the sim driver); its initial state is the program scenario's
  load_force: {value: 0.0, unit: N, note: "constant external force, positive against extension; fig. 9 is unloaded"}

controller:
  plant: plant.yaml                 # the nominal physical model the controller design uses
  config: controller.yaml           # design targets, limits and model estimates

dds:
  enabled: true
  domain_id: {value: 0, unit: "1", note: "DDS domain 0..230"}
  telemetry_decimation: {value: 10, unit: "1", note: "publish telemetry every Nth cycle; >= 1"}
  scope: loopback                   # loopback: this host only (built-in configuration); network: as dds.config says
  command_rate_limit: {value: 100, unit: 1/s, note: "commands per second from one writer (a burst of 10 first); more are rejected RATE_LIMITED; the stop commands are never limited"}
  config: ""                        # Cyclone DDS XML; "" with scope loopback; required with scope network

# The built-in program: the sequence of a scenario file (requests enable
# disable move hold resume reset_fault stop quick_stop; waits; states
# DISABLED PRESSURIZING READY TRACKING HOLD FAULT STOPPING), whose initial
# state is also the simulated plant's. It runs from the first cycle only
# with --io sim (when program_autostart is true) or with --autostart: on
# real I/O nothing moves until an operator sends ENABLE and then
# START_TRAJECTORY (its moves) or MOVE_TO over DDS. A stop command or a
# fault ends it.
program_autostart: true             # --io sim: run it from the first cycle; false: wait for the commands
program: scenarios/fig9-tracking.yaml
