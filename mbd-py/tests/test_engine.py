"""The engine examples: mbd.clutch_whoop and mbd.flywheel_whirl (runs of the seed engine)."""

import os

import pytest

import mbd


@pytest.fixture(scope="module")
def whoop():
    # One held engine cycle at rtol 1e-6: 0.56 s simulated, about 25 s in the test build.
    return mbd.clutch_whoop(3660.0, cycles=1, rtol=1e-6)


def test_clutch_whoop_summary(whoop):
    # The lever mode from the linear analysis: the seed's 250-270 Hz whoop band.
    f_lever = whoop["release_lever_natural_frequency_hz"]
    assert 250.0 < f_lever < 270.0
    # The whoop found in the response of one cycle lies within 10 % of it (4 cycles and
    # rtol 5e-8, the binary's defaults, bring it within 0.5 %).
    assert abs(whoop["whoop_error_relative"]) < 0.10
    assert whoop["whoop_error_relative"] == pytest.approx(
        whoop["whoop_frequency_hz"] / f_lever - 1.0
    )
    # Held near the set speed by the calibrated load and the governor's droop band
    # (docs/seed-engine.md: mean 3547 rpm over the binary's 4 cycles; 3502 over this one).
    assert whoop["rpm_governed"] == 3660.0
    assert whoop["mean_speed_rpm"] == pytest.approx(3660.0, rel=0.05)
    # Engine orders near the whoop: order k at k × rpm / 60 Hz within 10 %.
    for k in whoop["orders_near_whoop"]:
        assert abs(k * whoop["mean_speed_rpm"] / 60.0 / whoop["whoop_frequency_hz"] - 1) < 0.1
    assert whoop["impact_force_peak_n"] > 0.0
    assert whoop["whoop_intensity_mm"] > 0.0
    assert whoop["fix"] is False
    s = whoop["schedule"]
    assert s["window"][0] < s["window"][1] <= s["end"]
    assert whoop["steps"] > 0 and whoop["wall_time_s"] > 0.0


def test_clutch_whoop_bad_overrides_are_located_in_the_description():
    with pytest.raises(mbd.ModelError) as info:
        mbd.clutch_whoop(3660.0, set={"clutch.lever_mas": 0.2})
    e = info.value
    assert e.file == "clutch_220mm.ron" and e.line is not None and e.column is not None
    assert str(e).startswith(f"clutch_220mm.ron:{e.line}:{e.column}:")
    with pytest.raises(mbd.ModelError, match="engine.PATH=VALUE"):
        mbd.clutch_whoop(3660.0, set={"lever_mass": 0.2})
    with pytest.raises(mbd.ModelError, match="pedal.travel"):
        mbd.clutch_whoop(3660.0, set={"clutch.pedal.depress_time": 0.1})
    with pytest.raises(mbd.ModelError) as info:
        mbd.clutch_whoop(3660.0, set={"engine.shaft.web_width": -0.06})
    assert info.value.file == "engine_1_8l.ron" and info.value.line is not None


def test_clutch_whoop_arguments_are_checked():
    with pytest.raises(mbd.ModelError, match=r"rpm = 100.*\[300, 8000\] rpm"):
        mbd.clutch_whoop(100.0)
    with pytest.raises(mbd.ModelError, match="cycles = 0"):
        mbd.clutch_whoop(3660.0, cycles=0)
    with pytest.raises(mbd.ModelError, match="output_step = 10"):
        mbd.clutch_whoop(3660.0, output_step=10.0)
    with pytest.raises(mbd.ModelError, match="cannot read the model file"):
        mbd.clutch_whoop(3660.0, clutch="no/such/clutch.ron")


def test_flywheel_whirl_rigid_shaft_does_not_nod():
    # 0.3 s from rest with the rigid crankshaft: under a second of wall time.
    s = mbd.flywheel_whirl(0.3, rigid=True)
    assert s["crankshaft"] == "rigid" and s["t_end_s"] == 0.3
    st = s["steady_state"]
    assert st["cycles"] >= 1 and 0.0 < st["time_to_steady_state_s"] < 0.3
    assert st["speed_fluctuation_p2p_rpm"] == pytest.approx(2 * st["speed_fluctuation_rpm"])
    # A rigid shaft neither twists nor tilts the flywheel: the probes read round-off.
    assert s["nodding"]["p2p_mm"] < 1e-9
    assert max(o["amplitude"] for o in s["twist_orders_rad"]) < 1e-12
    orders = [o["order"] for o in s["torsional_orders_rpm"]]
    assert orders[:4] == [0.5, 1.0, 1.5, 2.0]
    assert s["steps"] > 0


def test_flywheel_whirl_arguments_are_checked():
    with pytest.raises(mbd.ModelError, match="runs no clutch"):
        mbd.flywheel_whirl(0.3, set={"clutch.lever_mass": 0.2})
    with pytest.raises(mbd.ModelError, match="t_end = -1"):
        mbd.flywheel_whirl(-1.0)
    with pytest.raises(mbd.ModelError) as info:
        mbd.flywheel_whirl(0.3, set={"engine.shaft.web_widht": 0.06})
    assert info.value.file == "engine_1_8l.ron" and info.value.line is not None


@pytest.mark.skipif(
    not os.environ.get("MBD_SLOW_TESTS"), reason="55 s in the test build: MBD_SLOW_TESTS=1"
)
def test_flywheel_whirl_matches_the_binarys_documented_run():
    # docs/seed-engine.md, flywheel-whirl at its defaults: 72 654 steps, mean 3594 rpm,
    # fluctuation ±80.0 rpm, steady after 1.57 s, nodding ±0.187 mm (p2p 0.373 mm).
    s = mbd.flywheel_whirl()
    st = s["steady_state"]
    assert s["steps"] == 72654
    assert round(st["mean_speed_rpm"]) == 3594
    assert round(st["speed_fluctuation_rpm"], 1) == 80.0
    assert round(st["time_to_steady_state_s"], 2) == 1.57
    assert round(s["nodding"]["amplitude_mm"], 3) == 0.187
    assert round(s["nodding"]["p2p_mm"], 3) == 0.373
