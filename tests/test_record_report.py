"""svsdp record / svsdp report: a short `svsdp-runtime --io sim` run recorded
over DDS on loopback into MCAP, checked with the mcap reader, and the report
recomputing the runtime's own summary from the log; bad input; a
`svsdp simulate` log; raw CAN frames over a pty; the Foxglove layout."""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from runtime_util import CONFIGS, ROOT, domain_id, start_runtime, summary, write_config
from svsdp.analysis import report
from svsdp.io import record
from svsdp.io.dds_types import Command, Setpoint, Status, Telemetry

RUN_S = 60.0         # at most: SIGTERM stops the run while TRACKING the move (the stop ramp matters),
                     # whenever the commands got through (a fixed duration raced them on a loaded machine)
PERIOD_S = 1e-3
CHANNELS = {"/svsdp/telemetry": Telemetry, "/svsdp/status": Status, "/svsdp/command": Command,
            "/svsdp/setpoint": Setpoint}
JSON_TYPES = {"integer": (int,), "number": (int, float, type(None)), "string": (str,), "boolean": (bool,)}


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "harness") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _wait_line(stream, prefix, timeout_s):
    """The first line of `stream` that starts with prefix (a reader thread, so that a silent process times out)."""
    found = {}

    def reader():
        for line in stream:
            if line.startswith(prefix):
                found["line"] = line
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(timeout_s)
    return found.get("line")


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """The recorder (`svsdp record --until-stopped`) started first,
    then the runtime with telemetry every cycle, stopped by SIGTERM while tracking, driven by DDS
    commands (program_autostart false). The runtime does not wait for
    readers: the first few cycles (discovery) may be published before the
    recorder is matched. They are DISABLED cycles here: the drive is enabled
    only once the recorder has said that telemetry arrives. Two rejected
    commands and a NaN setpoint (ignored by the runtime) go first."""
    from svsdp.dds_client import RuntimeClient

    tmp = tmp_path_factory.mktemp("record")
    cfg = write_config(tmp, {("dds", "telemetry_decimation"): 1, ("cycle", "duration"): RUN_S})
    cfg.write_text(cfg.read_text().replace("program_autostart: true", "program_autostart: false"))
    out, summary_path = tmp / "run.mcap", tmp / "summary.json"
    rec = subprocess.Popen([sys.executable, "-m", "svsdp.cli", "record", "--config", str(cfg), "--out", str(out),
                            "--until-stopped", "--duration", "60"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    proc = client = None
    try:
        line = _wait_line(rec.stdout, "svsdp record: domain", 30.0)
        assert line, f"the recorder did not start: {rec.poll()} {rec.stderr.read() if rec.poll() is not None else ''}"
        assert f"domain {domain_id()}" in line
        proc = start_runtime(["--config", str(cfg), "--io", "sim", "--summary", str(summary_path)])
        first = _wait_line(rec.stdout, "svsdp record: telemetry from cycle", 10.0)
        assert first, "no telemetry reached the recorder"
        client = RuntimeClient(domain_id(), CONFIGS / "cyclonedds.xml")
        client.wait_for(lambda s: s.running, 20.0)
        for kind, target in (("RESUME", math.nan), ("MOVE_TO", math.nan)):      # both rejected
            cid = client.send_command(kind, target)
            client.wait_for(lambda s, cid=cid: s.last_command_id == cid, 5.0)
        client.send_setpoint(math.nan)
        client.send_command("ENABLE")
        client.wait_for(lambda s: s.state_name == "READY", 10.0)
        client.send_command("MOVE_TO", 0.60)
        client.wait_for(lambda s: s.state_name == "TRACKING", 10.0)
        time.sleep(0.3)                      # well into the move (about 2 s long), its stop ramp to come
        proc.send_signal(signal.SIGTERM)     # a controlled stop, as at the end of the duration
        stdout, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 0, stdout + stderr
        rec_out, rec_err = rec.communicate(timeout=30)
        assert rec.returncode == 0, rec_out + rec_err
    finally:
        if client is not None:
            client.close()
        for p in (proc, rec):
            if p is not None and p.poll() is None:
                p.kill()
                p.communicate()
    return {"mcap": out, "summary": summary(summary_path), "tmp": tmp, "recorder_stdout": first + rec_out}


def _read(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summ = reader.get_summary()
        channels = {ch.topic: (ch, summ.schemas[ch.schema_id]) for ch in summ.channels.values()}
        messages = {topic: [] for topic in channels}
        for _schema, channel, message in reader.iter_messages():
            messages[channel.topic].append((message.log_time, json.loads(message.data)))
    return channels, messages


def test_mcap_has_every_channel_with_the_schema_fields(recorded_run):
    channels, messages = _read(recorded_run["mcap"])
    assert set(channels) == set(CHANNELS)
    for topic, cls in CHANNELS.items():
        channel, schema = channels[topic]
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        props = json.loads(schema.data)["properties"]
        idl = [f for f, _kind, _extra in record.idl_fields(cls)]
        assert set(idl) <= set(props), (topic, set(idl) - set(props))
        assert messages[topic], f"no message on {topic}"
        for _t, msg in messages[topic]:
            assert set(msg) == set(props), topic
            for name, value in msg.items():
                assert isinstance(value, JSON_TYPES[props[name]["type"]]), (topic, name, value)
    kinds = [m["kind_name"] for _t, m in messages["/svsdp/command"]]
    assert kinds == ["COMMAND_RESUME", "COMMAND_MOVE_TO", "COMMAND_ENABLE", "COMMAND_MOVE_TO"]
    assert [m["kind"] for _t, m in messages["/svsdp/command"]] == [4, 6, 0, 6]
    assert [m["target_m"] for _t, m in messages["/svsdp/command"]] == [None, None, None, 0.60]   # NaN -> null
    assert messages["/svsdp/setpoint"][0][1] == {"seq": 0, "x_m": None}
    assert messages["/svsdp/status"][-1][1]["running"] is False


def test_no_telemetry_gap_longer_than_three_periods(recorded_run):
    _channels, messages = _read(recorded_run["mcap"])
    tel = sorted((m["cycle"], m["t_s"], m["state"]) for _t, m in messages["/svsdp/telemetry"])
    cycles = [c for c, _, _ in tel]
    assert len(set(cycles)) == len(cycles)
    # what discovery may have cost: DISABLED cycles before the first recorded one
    assert tel[0][2] == 0 and cycles[0] < 200, f"recording began at cycle {cycles[0]}"
    assert f"telemetry from cycle {cycles[0]}" in recorded_run["recorder_stdout"]
    assert cycles[-1] + 1 == recorded_run["summary"]["cycles"]          # through the last cycle
    steps = [b - a for a, b in zip(cycles, cycles[1:])]
    assert max(steps) <= 3, f"telemetry gap of {max(steps)} cycles"
    dts = [b - a for (_, a, _), (_, b, _) in zip(tel, tel[1:])]
    assert max(dts) <= 3 * PERIOD_S + 1e-9
    # receive times: in order and without a long stall (the runtime writes in bursts of <= 10 ms)
    log_times = sorted(t for t, _m in messages["/svsdp/telemetry"])
    assert max(b - a for a, b in zip(log_times, log_times[1:])) < 0.5e9


def test_report_recomputes_the_runtime_summary(recorded_run):
    out = recorded_run["tmp"] / "report"
    info = report.report(recorded_run["mcap"], out)
    rt = recorded_run["summary"]
    written = json.loads((out / "summary.json").read_text())
    assert written["max_abs_tracking_error_m"] == pytest.approx(info["max_abs_tracking_error_m"])
    for key in ("max_abs_tracking_error_m", "min_pA_Pa", "min_pB_Pa"):
        assert written[key] == pytest.approx(rt[key], rel=0.01), key
    assert written["cycles"] == rt["cycles"]
    assert written["final_state"] == rt["final_state"] == "DISABLED"
    assert written["state_at_stop"] == rt["state_at_stop"] == "TRACKING"
    assert written["commands_rejected"] == rt["commands_rejected"] == 2
    assert written["commands_accepted"] == rt["commands_accepted"] == 2
    assert written["overruns"] == rt["overruns"] and written["fault_reasons"] == rt["fault_reasons"] == []
    lg = written["log"]
    assert lg["telemetry_decimation"] == 1 and lg["final_status"] and lg["runtime_end_in_log"]
    assert lg["missing_samples"] == lg["first_cycle"]                  # only the start, before discovery
    # the stop at exit (QUICK_STOP: STOPPING, then the safe outputs) is in the log and
    # marked; it decelerates under control, within the following-error window
    assert written["log"]["stop_ramp_samples"] > 20
    _channels, messages = _read(recorded_run["mcap"])
    stopping = [abs(m["x_ref_m"] - m["x_m"]) for _t, m in messages["/svsdp/telemetry"] if m["state"] == 6]
    assert stopping and max(stopping) < 0.01
    for name in ("fig9-tracking.png", "fig7-level.png", "drive.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000, name


def test_report_cli(recorded_run):
    out = recorded_run["tmp"] / "report-cli"
    proc = subprocess.run([sys.executable, "-m", "svsdp.cli", "report", str(recorded_run["mcap"]), "--out", str(out)],
                          capture_output=True, text=True, env=_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "max tracking error" in proc.stdout and (out / "summary.json").is_file()


def test_report_of_a_cut_off_log(recorded_run, tmp_path):
    """A recorder killed mid-run leaves no summary section and a cut-off
    record: what is there is reported, and without the runtime's end no stop
    ramp is taken out."""
    data = recorded_run["mcap"].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    info = report.report(cut, tmp_path / "out", figures=False)
    lg = info["log"]
    assert lg["truncated"] and not lg["final_status"] and not lg["runtime_end_in_log"]
    assert lg["stop_ramp_samples"] == 0 and lg["max_cycle_step"] == 1
    assert 0 < lg["telemetry_samples"] < recorded_run["summary"]["cycles"]
    assert info["cycles"] == lg["last_cycle"] + 1


def _write_mcap(path, channels):
    """channels: {topic: (properties, [messages])}."""
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        for topic, (props, msgs) in channels.items():
            sid = w.register_schema(name=topic, encoding="jsonschema", data=json.dumps(
                {"type": "object", "properties": {p: {"type": "number"} for p in props}}).encode())
            cid = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            for i, m in enumerate(msgs):
                w.add_message(channel_id=cid, log_time=i, publish_time=i, data=json.dumps(m).encode())
        w.finish()


def test_bad_input_names_the_missing_channels(tmp_path):
    bad = tmp_path / "status-only.mcap"
    _write_mcap(bad, {"/svsdp/status": (["cycle"], [{"cycle": 1}])})
    with pytest.raises(report.ReportError) as exc:
        report.report(bad, tmp_path / "out")
    msg = str(exc.value)
    assert "/svsdp/telemetry" in msg and "/svsdp/plant" in msg and "/svsdp/controller" in msg
    assert "/svsdp/status" in msg                      # what the file has
    proc = subprocess.run([sys.executable, "-m", "svsdp.cli", "report", str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, env=_env(), timeout=60)
    assert proc.returncode == 2 and "/svsdp/telemetry" in proc.stderr and "Traceback" not in proc.stderr

    # a telemetry channel without some fields: those are named
    fields = [f for f in report.TELEMETRY_FIELDS if f not in ("pA_Pa", "state")]
    partial = tmp_path / "partial.mcap"
    _write_mcap(partial, {"/svsdp/telemetry": (fields, [{f: 0 for f in fields}])})
    with pytest.raises(report.ReportError, match=r"pA_Pa, state of /svsdp/telemetry"):
        report.report(partial, tmp_path / "out")

    # a simulate log with the plant but not the controller channel
    plant_only = tmp_path / "plant.mcap"
    _write_mcap(plant_only, {"/svsdp/plant": (report.PLANT_FIELDS, [{f: 0 for f in report.PLANT_FIELDS}])})
    with pytest.raises(report.ReportError, match="channel /svsdp/controller"):
        report.report(plant_only, tmp_path / "out")

    not_mcap = tmp_path / "x.mcap"
    not_mcap.write_text("{}")
    with pytest.raises(report.ReportError, match="not a readable MCAP"):
        report.report(not_mcap, tmp_path / "out")


def test_report_of_a_simulate_log_matches_the_harness_summary(tmp_path):
    from svsdp.io.mcap_log import write_run
    from svsdp.sim.run import run_scenario

    run = run_scenario("fig9-tracking")
    path = tmp_path / "fig9.mcap"
    write_run(path, run.scenario.name, run.result["log"], controller=run.result["controller"])
    info = report.report(path, tmp_path / "out")
    assert info["source"] == "svsdp simulate" and info["scenario"] == "fig9-tracking"
    for key in ("sim_time_s", "min_pA_Pa", "min_pB_Pa", "max_pA_Pa", "max_pB_Pa", "final_x_m",
                "max_abs_tracking_error_m", "rms_tracking_error_m", "min_valve_flow_ref_m3ps",
                "min_chamber_pressure_while_moving_Pa"):
        assert info[key] == pytest.approx(run.summary[key], rel=1e-12), key
    assert info["final_state"] == run.summary["final_state"] and info["faults"] == run.summary["faults"]
    assert info["nan_detected"] == run.summary["nan_detected"]
    assert (tmp_path / "out" / "fig9-tracking.png").stat().st_size > 20000


def test_can_frames_over_a_pty(tmp_path):
    """--can slcan:DEVICE: frames sent with python-can from the other end of a
    pty link are recorded raw, and decoded when their ID is in the DBC."""
    import can
    import cantools

    from svsdp.io.can_bench import DEFAULT_DBC, open_pty_pair

    db = cantools.database.load_file(str(DEFAULT_DBC))
    out = tmp_path / "can.mcap"
    with open_pty_pair() as link:
        rec_path, sender_path = link
        rec = record.Recorder(out, domain_id(), CONFIGS / "cyclonedds.xml", can=f"slcan:{rec_path}")
        rec.open()
        thread = threading.Thread(target=rec.run, kwargs={"duration_s": 30.0}, daemon=True)
        thread.start()
        bus = can.Bus(interface="slcan", channel=sender_path, bitrate=1_000_000, sleep_after_open=0, timeout=0.01)
        try:
            pos = db.get_message_by_name("Position")
            prs = db.get_message_by_name("ChamberPressures")
            bus.send(can.Message(arbitration_id=pos.frame_id, is_extended_id=False,
                                 data=pos.encode({"Position": 0.123456})))
            bus.send(can.Message(arbitration_id=prs.frame_id, is_extended_id=False,
                                 data=prs.encode({"PressureA": 30e5, "PressureB": 45e5})))
            bus.send(can.Message(arbitration_id=0x555, is_extended_id=False, data=b"\x01\x02"))
            bus.send(can.Message(arbitration_id=pos.frame_id, is_extended_id=False, data=b"\x01"))  # wrong DLC
            deadline = time.monotonic() + 10.0
            while rec.stats.counts.get("/svsdp/can", 0) < 4 and time.monotonic() < deadline:
                time.sleep(0.05)
        finally:
            rec.stop.set()
            thread.join(10.0)
            rec.close()
            bus.shutdown()
    channels, messages = _read(out)
    assert "/svsdp/can" in channels
    props = json.loads(channels["/svsdp/can"][1].data)["properties"]
    frames = [m for _t, m in messages["/svsdp/can"]]
    assert len(frames) == 4, frames
    for f in frames:
        assert set(f) == set(props)
    p, c, u, w = frames
    assert p["name"] == "Position" and p["id"] == 0x182 and p["dlc"] == 3
    assert p["signals"]["Position"] == pytest.approx(0.123456, abs=1e-6)
    assert c["signals"]["PressureA"] == pytest.approx(30e5, abs=1000) and c["signals"]["PressureB"] == pytest.approx(
        45e5, abs=1000)
    assert u == {"id": 0x555, "extended": False, "remote": False, "error": False, "dlc": 2, "data": "0102",
                 "name": "", "decode_error": "", "signals": {}}
    assert w["name"] == "Position" and w["decode_error"] and w["signals"] == {}
    assert set(props["signals"]["properties"]) >= {"Position", "PressureA", "SpeedRef", "State"}


def test_foxglove_layout_refers_to_recorded_fields():
    layout = json.loads((CONFIGS / "foxglove" / "svsdp-layout.json").read_text())
    assert {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"} <= set(layout)
    fields = {topic: {f for f, _k, _e in record.idl_fields(cls)} | ({"kind_name"} if cls is Command else set())
              for topic, cls in CHANNELS.items()}
    script_outputs = {}
    for node in layout["userNodes"].values():
        src = node["sourceCode"]
        topic = src.split('export const output = "', 1)[1].split('"', 1)[0]
        script_outputs[topic] = src
    paths = []
    for panel_id, cfg in layout["configById"].items():
        kind = panel_id.split("!", 1)[0]
        if kind in ("Plot", "StateTransitions"):
            paths += [p["value"] for p in cfg["paths"]]
        elif kind == "RawMessages":
            assert cfg["topicPath"] in fields
    assert paths
    for path in paths:
        topic, _, field = path.partition(".")
        if topic in script_outputs:
            assert f"{field}:" in script_outputs[topic], path
        else:
            assert field in fields[topic], path

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    for must in ("/svsdp/telemetry.x_m", "/svsdp/telemetry.x_ref_m", "/svsdp/telemetry.valve_a_cmd"):
        assert must in paths
