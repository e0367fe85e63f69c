"""MCAP logs with JSON-schema channels (Foxglove plots them as is)."""
from __future__ import annotations

import json
import pathlib

import numpy as np
from mcap.writer import Writer

# Channel /svsdp/plant: field of the MCAP message -> field of the plant log.
PLANT_CHANNEL = {
    "t_s": "t_s", "x_m": "x_m", "xdot_mps": "xdot_mps", "pA_Pa": "pA_Pa", "pB_Pa": "pB_Pa",
    "pm2_Pa": "pm2_Pa", "wm_radps": "wm_radps", "q_p1_m3ps": "q_p1_m3ps", "q_p2_m3ps": "q_p2_m3ps",
    "q_p3_m3ps": "q_p3_m3ps", "q_cvap21_m3ps": "q_cvap21_m3ps", "q_cvt2_m3ps": "q_cvt2_m3ps",
    "q_av_m3ps": "q_av_m3ps", "q_bv_m3ps": "q_bv_m3ps", "valve_a_opening": "valve_a_opening",
    "valve_b_opening": "valve_b_opening", "motor_torque_Nm": "motor_torque_Nm",
    "friction_force_N": "friction_force_N",
    # power model (paper eq. 28-32) and the load-hold valves
    "pump_torque_Nm": "pump_torque_Nm", "copper_loss_W": "copper_loss_W", "pump_power_W": "pump_power_W",
    "electrical_power_W": "electrical_power_W", "hydraulic_output_power_W": "hydraulic_output_power_W",
    "load_force_N": "load_force_N", "p_line_a_Pa": "p_line_a_Pa", "p_line_b_Pa": "p_line_b_Pa",
    "q_hold_a_m3ps": "q_hold_a_m3ps", "q_hold_b_m3ps": "q_hold_b_m3ps", "hold_a_opening": "hold_a_opening",
    "hold_b_opening": "hold_b_opening",
}
INPUT_CHANNEL = {"t_s": None, "wm_ref_radps": "wm_ref_radps", "valve_a_cmd": "valve_a_cmd",
                 "valve_b_cmd": "valve_b_cmd", "load_force_N": "load_force_N"}
# Channel /svsdp/controller: field of the MCAP message -> field of svsdp_controller_outputs_t.
CONTROLLER_CHANNEL = {
    "t_s": None, "x_ref_m": "x_ref_m", "xdot_ref_mps": "v_ref_mps", "xddot_ref_mps2": "a_ref_mps2",
    "pL_Pa": "pL_Pa", "pH_Pa": "pH_Pa", "pH_ref_Pa": "pH_ref_Pa", "ql_m3ps": "ql_m3ps", "qh_m3ps": "qh_m3ps",
    "qh_max_m3ps": "qh_max_m3ps", "wm_ref_radps": "wm_ref_radps", "q_av_ref_m3ps": "q_av_ref_m3ps",
    "q_bv_ref_m3ps": "q_bv_ref_m3ps", "valve_a_cmd": "valve_a_cmd", "valve_b_cmd": "valve_b_cmd",
    "kad_m3psPa": "kad_m3psPa", "h": "h", "state": "state", "faults": "faults", "flags": "flags",
    "pL_load_Pa": "pL_load_Pa", "hold_valve_a_cmd": "hold_valve_a_cmd", "hold_valve_b_cmd": "hold_valve_b_cmd",
    "hold_phase": "hold_phase",
}


def _schema(title: str, fields) -> bytes:
    return json.dumps({"title": title, "type": "object",
                       "properties": {name: {"type": "number"} for name in fields}}).encode()


def write_run(path: str | pathlib.Path, scenario_name: str, log: np.ndarray, inputs: np.ndarray | None = None,
              controller: np.ndarray | None = None) -> None:
    """One message per log row on /svsdp/plant, and on /svsdp/inputs (open
    loop) or /svsdp/controller (closed loop) when given."""
    streams = [("/svsdp/plant", "svsdp.Plant", PLANT_CHANNEL, log)]
    if inputs is not None:
        streams.append(("/svsdp/inputs", "svsdp.PlantInputs", INPUT_CHANNEL, inputs))
    if controller is not None:
        streams.append(("/svsdp/controller", "svsdp.Controller", CONTROLLER_CHANNEL, controller))
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="svsdp")
        channels = {}
        for topic, title, fields, _rows in streams:
            schema_id = writer.register_schema(name=title, encoding="jsonschema", data=_schema(title, fields))
            channels[topic] = writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_id,
                                                      metadata={"scenario": scenario_name})
        for k in range(len(log)):
            t_s = float(log["t_s"][k])
            stamp = int(round(t_s * 1e9))
            for topic, _title, fields, rows in streams:
                msg = {name: (t_s if src is None else rows[src][k].item()) for name, src in fields.items()}
                writer.add_message(channel_id=channels[topic], log_time=stamp, publish_time=stamp,
                                   data=json.dumps(msg).encode())
        writer.finish()
