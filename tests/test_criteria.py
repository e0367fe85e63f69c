"""svsdp.testing.criteria on made-up signals: the worst violation's time and value in
the message, the limits inclusive as the acceptance tests had them, NaN a
failure, moves at the edges of a run, telemetry samples as a source."""
import dataclasses
import math

import numpy as np
import pytest

from svsdp.testing.criteria import (Worst, assert_margins, assert_pressure_floor, assert_tracking_error,
                                    assert_valve_flows_nonnegative, move_segments, signals)

TRACKING, READY, PRESSURIZING = 3, 2, 1


def run(n=1000, dt=1e-3):
    """A 1 s run: READY, a move from 0.2 s to 0.8 s, READY; pressures 30 bar."""
    t = np.arange(n) * dt
    moving = (t >= 0.2) & (t < 0.8)
    return {"t_s": t, "x_m": np.full(n, 0.1), "x_ref_m": np.full(n, 0.1), "v_ref_mps": np.where(moving, 0.1, 0.0),
            "pA_Pa": np.full(n, 30e5), "pB_Pa": np.full(n, 35e5), "state": np.where(moving, TRACKING, READY),
            "q_av_ref_m3ps": np.full(n, 1e-5), "q_bv_ref_m3ps": np.full(n, 2e-5)}


def test_tracking_error_reports_the_worst_sample():
    sig = run()
    sig["x_m"][300:310] += 0.3e-3
    sig["x_m"][450] += 0.62e-3
    with pytest.raises(AssertionError) as err:
        assert_tracking_error(sig, 0.5e-3)
    assert str(err.value).startswith("tracking error 0.620 mm at t = 0.450 s exceeds 0.500 mm (state TRACKING;")
    assert "the only failing sample" in str(err.value)
    worst = assert_tracking_error(sig, 0.62e-3 + 1e-12)
    assert worst == Worst("tracking error", 0.45, pytest.approx(0.62e-3), 0.62e-3 + 1e-12, "TRACKING", 450)


def test_tracking_error_limit_is_inclusive_and_states_select():
    sig = run()
    sig["x_m"][:] = sig["x_ref_m"][:] = 0.0
    sig["x_m"][:100] = 0.5e-3                     # exactly the limit while READY
    sig["state"][:50] = PRESSURIZING
    sig["x_m"][:50] += 5e-3                       # not enabled: not counted
    assert assert_tracking_error(sig, 0.5e-3).value == pytest.approx(0.5e-3)
    with pytest.raises(AssertionError, match=r"5\.500 mm at t = 0\.000 s .*state PRESSURIZING"):
        assert_tracking_error(sig, 0.5e-3, states=None)


def test_tracking_error_nan_fails():
    sig = run()
    sig["x_m"][700] = math.nan
    with pytest.raises(AssertionError, match=r"tracking error nan mm at t = 0\.700 s"):
        assert_tracking_error(sig, 1.0)


def test_pressure_floor_late_and_during_a_move():
    sig = run()
    sig["pA_Pa"][760] = 24e5               # 0.56 s after the start: below 25 bar
    with pytest.raises(AssertionError) as err:
        assert_pressure_floor(sig, 25e5, settle_s=0.5, move_floor_Pa=5e5)
    assert str(err.value) == ("lower chamber pressure 24.00 bar (chamber A) at t = 0.760 s is below 25.00 bar "
                              "(from 0.5 s after the move start) in move 1 of 1 (started at t = 0.200 s)")
    sig["pA_Pa"][760] = 25e5               # at the floor: fine
    sig["pB_Pa"][250] = 5e5                # not above 5 bar, before the settling time
    with pytest.raises(AssertionError, match=r"5\.00 bar \(chamber B\) at t = 0\.250 s is not above 5\.00 bar "
                                             r"\(throughout a move\)"):
        assert_pressure_floor(sig, 25e5)
    sig["pB_Pa"][250] = 6e5
    worst = assert_pressure_floor(sig, 25e5)
    assert (worst.t_s, worst.value) == (pytest.approx(0.76), 25e5)
    sig["pA_Pa"][900] = 1e5                # after the move: not checked
    assert_pressure_floor(sig, 25e5)


def test_pressure_floor_where_and_no_move():
    sig = run()
    sig["pA_Pa"][50] = 20e5
    with pytest.raises(AssertionError, match=r"20\.00 bar \(chamber A\) at t = 0\.050 s is below 27\.00 bar "
                                             r"\(state READY\); the only failing sample of 1000 checked"):
        assert_pressure_floor(sig, 27e5, where=np.ones(1000, dtype=bool))
    sig["v_ref_mps"][:] = 0.0
    with pytest.raises(AssertionError, match="no move"):
        assert_pressure_floor(sig, 25e5)


def test_moves_at_the_edges_of_a_run():
    sig = run()
    sig["v_ref_mps"][:100] = 0.1
    sig["v_ref_mps"][950:] = -0.1
    assert move_segments(sig) == [(0, 100), (200, 800), (950, 1000)]


def test_valve_flows():
    sig = run()
    sig["q_bv_ref_m3ps"][333] = -2e-6
    sig["q_av_ref_m3ps"][500] = -1e-6
    with pytest.raises(AssertionError) as err:
        assert_valve_flows_nonnegative(sig)
    text = str(err.value)
    assert text.startswith("valve B flow reference -2e-06 m^3/s (-0.12 l/min) at t = 0.333 s (state TRACKING) "
                           "is below 0 m^3/s")
    assert "; valve A flow reference -1e-06 m^3/s" in text
    sig["q_av_ref_m3ps"][500] = sig["q_bv_ref_m3ps"][333] = 0.0
    assert assert_valve_flows_nonnegative(sig).value == 0.0


@dataclasses.dataclass
class Sample:          # the fields of svsdp.io.dds_types.Telemetry the criteria read
    t_s: float
    x_m: float
    x_ref_m: float
    xdot_ref_mps: float
    pA_Pa: float
    pB_Pa: float
    state: int


def test_telemetry_samples_are_a_source():
    samples = [Sample(k * 0.01, 0.1, 0.1 + (1e-3 if k == 42 else 0.0), 0.1 if 10 <= k < 60 else 0.0, 30e5, 30e5,
                      TRACKING) for k in range(100)]
    assert set(signals(samples)) >= {"t_s", "x_m", "x_ref_m", "v_ref_mps", "state"}
    with pytest.raises(AssertionError, match=r"tracking error 1\.000 mm at t = 0\.420 s exceeds 0\.500 mm"):
        assert_tracking_error(samples, 0.5e-3)
    assert move_segments(samples) == [(10, 60)]
    with pytest.raises(KeyError, match="q_av_ref_m3ps"):
        assert_valve_flows_nonnegative(samples)


def test_margins_from_a_table():
    def row(loop, x, p0, pm, gm, stable=True):
        return {"loop": loop, "x_m": x, "p0_Pa": p0, "pm_deg": pm, "gm_dB": gm, "closed_loop_stable": stable}

    table = {"loops": [row("motion", x, p, 60.0, 9.0) for x in (0.1, 0.5) for p in (4e5, 30e5)]
             + [row("level", x, p, 70.0, 20.0) for x in (0.1, 0.5) for p in (4e5, 30e5, 100e5)]}
    assert assert_margins(table) is table
    table["loops"][1] = row("motion", 0.1, 30e5, 44.0, 5.0)
    table["loops"][5] = row("level", 0.1, 30e5, 70.0, 20.0, stable=False)
    with pytest.raises(AssertionError) as err:
        assert_margins(table)
    text = str(err.value)
    assert "motion loop phase margin 44.0 deg at x = 0.100 m, p0 = 30 bar is below 45 deg (gain margin 5.0 dB " \
           "there; 1 of 4 operating points of the motion loop fail)" in text
    assert "motion loop gain margin 5.0 dB at x = 0.100 m, p0 = 30 bar is below 6 dB" in text
    assert "level loop closed-loop unstable at x = 0.100 m, p0 = 30 bar" in text
    assert_margins(table, motion=(40.0, 5.0), require_stable=False)
    with pytest.raises(AssertionError, match="no row at 200 bar"):
        assert_margins(table, motion=None, level_pressures_Pa=(200e5,))
