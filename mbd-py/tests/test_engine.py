"""The engine examples: mbd.clutch_whoop (one run of the seed engine with its clutch)."""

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
    # Held at the set speed by the calibrated load.
    assert whoop["rpm_governed"] == 3660.0
    assert whoop["mean_speed_rpm"] == pytest.approx(3660.0, rel=0.01)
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
