"""The DDS types of configs/svsdp.idl for the cyclonedds Python binding.

A field-by-field mirror (names, order, types, bounds, @final); keep both in
step. IDL -> Python: unsigned long long -> types.uint64, unsigned long ->
types.uint32, long -> types.int32, double -> types.float64, boolean -> bool,
string<N> -> types.bounded_str[N], the enum -> IdlEnum (32 bit, as IDL).
"""
from dataclasses import dataclass

from cyclonedds.idl import IdlEnum, IdlStruct
from cyclonedds.idl import types
from cyclonedds.idl.annotations import final

TOPIC_TELEMETRY = "svsdp/telemetry"
TOPIC_STATUS = "svsdp/status"
TOPIC_COMMAND = "svsdp/command"
TOPIC_SETPOINT = "svsdp/setpoint"


class CommandKind(IdlEnum, typename="svsdp::CommandKind"):
    COMMAND_ENABLE = 0
    COMMAND_DISABLE = 1
    COMMAND_START_TRAJECTORY = 2
    COMMAND_HOLD = 3
    COMMAND_RESUME = 4
    COMMAND_RESET_FAULT = 5
    COMMAND_MOVE_TO = 6
    COMMAND_STOP = 7
    COMMAND_QUICK_STOP = 8


@final
@dataclass
class Telemetry(IdlStruct, typename="svsdp::Telemetry"):
    cycle: types.uint64
    t_s: types.float64
    x_m: types.float64
    x_ref_m: types.float64
    xdot_ref_mps: types.float64
    pA_Pa: types.float64
    pB_Pa: types.float64
    pL_Pa: types.float64
    pH_Pa: types.float64
    pH_ref_Pa: types.float64
    wm_radps: types.float64
    wm_ref_radps: types.float64
    valve_a_cmd: types.float64
    valve_b_cmd: types.float64
    ql_m3ps: types.float64
    qh_m3ps: types.float64
    state: types.int32


@final
@dataclass
class Status(IdlStruct, typename="svsdp::Status"):
    cycle: types.uint64
    t_s: types.float64
    state: types.int32
    state_name: types.bounded_str[24]
    faults: types.uint32
    fault_reasons: types.bounded_str[256]
    rt_active: bool
    running: bool
    overruns: types.uint64
    latency_p50_s: types.float64
    latency_p99_s: types.float64
    latency_p999_s: types.float64
    latency_max_s: types.float64
    exec_max_s: types.float64
    rx_frames: types.uint64
    tx_frames: types.uint64
    unknown_id: types.uint64
    wrong_dlc: types.uint64
    out_of_range: types.uint64
    malformed: types.uint64
    overflow: types.uint64
    input_timeouts: types.uint64
    commands_accepted: types.uint64
    commands_rejected: types.uint64
    last_command_id: types.uint32
    last_rejection: types.bounded_str[128]
    command_rejections: types.bounded_str[256]
    setpoints_accepted: types.uint64
    setpoints_rejected: types.uint64
    last_setpoint_rejection: types.bounded_str[128]
    stale_inputs: types.bounded_str[32]
    drive_status: types.uint32
    fault_cycle: types.uint64
    fault_time_s: types.float64


@final
@dataclass
class Command(IdlStruct, typename="svsdp::Command"):
    id: types.uint32
    kind: types.int32          # a CommandKind value (a plain long on the wire: any value reaches the runtime)
    target_m: types.float64


@final
@dataclass
class Setpoint(IdlStruct, typename="svsdp::Setpoint"):
    seq: types.uint64
    x_m: types.float64


# integer fields whose values are an enum's (on the wire a plain long, so
# that any value reaches the runtime): (struct, field) -> enum
ENUM_VALUED = {("Command", "kind"): CommandKind}
