"""The emulated rig on a CAN bus, with or without a master (docs/real-rig.md).

    python -m svsdp.canopen.demo                 # in-process bus, python-canopen as the master
    python -m svsdp.canopen.demo --serve --interface socketcan --channel vcan0
                                                 # the emulators alone, for an external master

Without --serve, python-canopen's BaseNode402 and RemoteNodes (the same EDS
files) bring the nodes up, send SYNC, enable the drive in cyclic synchronous
velocity, run the pumps forward then back and print what the PDOs carry.
"""
from __future__ import annotations

import argparse
import sys
import time

import canopen

from .analog_io import PRESSURE_UNIT_PA, AnalogIO
from .drive import VELOCITY_UNIT_RADPS, Drive
from .node import eds_path
from .position import POSITION_UNIT_M, PositionSensor


def build_rig(network, drive_id=5, position_id=6, io_id=7, with_plant=True, x0_m=0.35,
              pA0_Pa=None, pB0_Pa=None, period_s=0.005):
    """The three emulators on ``network`` and, with_plant, the plant coupled
    to them: at rest at ``x0_m`` with the chamber pressures (default tank
    pressure), ``period_s`` of plant time per SYNC (the master's SYNC period)."""
    drive, pos, io = Drive(network, drive_id), PositionSensor(network, position_id), AnalogIO(network, io_id)
    coupling = None
    if with_plant:
        from .. import paths
        from ..sim.plant import Plant
        from .cosim import PlantCoupling
        plant = Plant.from_yaml(paths.config_dir() / "plant.yaml")
        p0 = plant.params["fluid.tank_pressure"]
        plant.reset(x0_m, p0 if pA0_Pa is None else pA0_Pa, p0 if pB0_Pa is None else pB0_Pa)
        coupling = PlantCoupling(plant, drive, pos, io, period_s=period_s)
    return drive, pos, io, coupling


def run_master(master, args, out=None) -> None:
    out = out if out is not None else sys.stdout   # at call time: a default bound at import keeps a stale stream
    from canopen.profiles.p402 import BaseNode402
    drive = BaseNode402(args.drive_id, str(eds_path("drive-cia402.eds")))
    pos = canopen.RemoteNode(args.position_id, str(eds_path("position-cia406.eds")))
    io = canopen.RemoteNode(args.io_id, str(eds_path("analog-io-cia401.eds")))
    for node in (drive, pos, io):
        master.add_node(node)
        node.nmt.wait_for_heartbeat(timeout=2.0)
        node.tpdo.read()
        node.rpdo.read()
    drive.setup_402_state_machine(read_pdos=False)
    period = args.sync_ms / 1000.0
    drive.rpdo[1].start(period)
    io.rpdo[1].start(period)
    master.sync.start(period)
    master.nmt.state = "OPERATIONAL"      # broadcast: every node
    time.sleep(5 * period)
    drive.op_mode = "CYCLIC SYNCHRONOUS VELOCITY"
    drive.state = "OPERATION ENABLED"
    print(f"drive: {drive.state}", file=out)
    print(" t/s   speed ref/(rad/s)  speed/(rad/s)  x/mm      pA/bar  pB/bar  valves", file=out)
    t0 = time.monotonic()
    for speed, valves, seconds in ((40.0, 0.0, 1.0), (-40.0, 0.0, 1.0), (0.0, 0.3, 0.5)):
        drive.rpdo[1]["Target velocity"].raw = round(speed / VELOCITY_UNIT_RADPS)
        io.rpdo[1][0].raw = io.rpdo[1][1].raw = round(valves * 32000)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            time.sleep(0.25)
            w = drive.tpdo_values.get(0x606C, 0) * VELOCITY_UNIT_RADPS
            x = pos.tpdo[1][0].raw * POSITION_UNIT_M
            pa, pb = (io.tpdo[1][i].raw * PRESSURE_UNIT_PA for i in (0, 1))
            print(f"{time.monotonic() - t0:4.1f}  {speed:17.1f}  {w:13.1f}  {x * 1e3:8.3f}  {pa / 1e5:6.2f}  "
                  f"{pb / 1e5:6.2f}  {valves:.2f}", file=out)
    drive.state = "SWITCH ON DISABLED"
    print(f"drive: {drive.state}", file=out)
    drive.rpdo[1].stop()
    io.rpdo[1].stop()
    master.sync.stop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m svsdp.canopen.demo", description=__doc__.splitlines()[0])
    ap.add_argument("--interface", default="virtual", help="python-can interface (virtual, socketcan, slcan, ...)")
    ap.add_argument("--channel", default="svsdp-canopen-demo")
    ap.add_argument("--bitrate", type=int, default=None)
    ap.add_argument("--drive-id", type=int, default=5)
    ap.add_argument("--position-id", type=int, default=6)
    ap.add_argument("--io-id", type=int, default=7)
    ap.add_argument("--sync-ms", type=float, default=20.0, help="the SYNC period: the demo master's, and with the plant its time per SYNC (--serve: the "
                         "external master's)")
    ap.add_argument("--no-plant", action="store_true", help="the emulators without the simulated plant")
    ap.add_argument("--serve", action="store_true", help="the emulators only, until --duration or Ctrl-C")
    ap.add_argument("--duration", type=float, default=None, help="with --serve: seconds to run")
    args = ap.parse_args(argv)
    bus_args = {"interface": args.interface, "channel": args.channel}
    if args.bitrate:
        bus_args["bitrate"] = args.bitrate
    emulated = canopen.Network()
    emulated.connect(**bus_args)
    master = None
    drive, pos, io, coupling = build_rig(emulated, args.drive_id, args.position_id, args.io_id,
                                         with_plant=not args.no_plant, period_s=args.sync_ms / 1000.0)
    try:
        if not args.serve:
            master = canopen.Network()
            master.connect(**bus_args)
        for node in (drive, pos, io):
            node.start()
        if coupling:
            coupling.start()
        if args.serve:
            print(f"emulating drive {args.drive_id}, position {args.position_id}, I/O {args.io_id} on "
                  f"{args.interface}:{args.channel}" + ("" if coupling else " (no plant)"))
            end = None if args.duration is None else time.monotonic() + args.duration
            try:
                while end is None or time.monotonic() < end:
                    time.sleep(0.1)
            except KeyboardInterrupt:
                pass
        else:
            run_master(master, args)
    finally:
        if coupling:
            coupling.stop()
        for node in (drive, pos, io):
            node.stop()
        if master is not None:
            master.disconnect()
        emulated.disconnect()
    return 0


if __name__ == "__main__":
    sys.exit(main())
