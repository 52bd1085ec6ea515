"""Model.run: results against closed forms, numpy shapes, pandas, failures; Model.modes."""

import math
import threading

import numpy as np
import pytest

import mbd
from conftest import example_model, test_model

PENDULUM = example_model("pendulum.ron")
SPRING_MASS = example_model("spring_mass.ron")

# examples/models/spring_mass.ron: m = 0.8 kg on a vertical guide, k = 2000 N/m,
# c = 6 N s/m, released at the spring's free length under g = 9.81 m/s².
M, K, C, G = 0.8, 2000.0, 6.0, 9.81


def spring_mass_z(t, m=M):
    """Closed form of the released mass: z = −δ (1 − e^{−ζωt} (cos ω_d t + ζ/√(1−ζ²) sin ω_d t))."""
    delta = m * G / K
    wn = math.sqrt(K / m)
    zeta = C / (2.0 * math.sqrt(K * m))
    wd = wn * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * wn * t)
    return -delta * (1.0 - decay * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))


def elliptic_k(k):
    """Complete elliptic integral of the first kind by the arithmetic-geometric mean."""
    a, b = 1.0, math.sqrt(1.0 - k * k)
    while abs(a - b) > 1e-15:
        a, b = (a + b) / 2.0, math.sqrt(a * b)
    return math.pi / (2.0 * a)


def test_spring_mass_follows_the_damped_closed_form():
    r = mbd.load(SPRING_MASS).run()
    assert r.summary["status"] == "ok"
    assert r.time.shape == (1001,)  # 0 to 1 s every 1 ms
    assert r.values.shape == (1001, len(r.channels))
    assert r.channels[0] == "time"
    assert np.allclose(r.time, np.linspace(0.0, 1.0, 1001), rtol=0, atol=1e-12)
    err = np.max(np.abs(r["mass.z"] - spring_mass_z(r.time)))
    # δ = m g / k = 3.924 mm. The model's rtol 1e-8: 1.06e-7 m = 2.7e-5 δ measured;
    # rtol 1e-10: 3.7e-9 m.
    assert err < 5e-5 * M * G / K, err
    tight = mbd.load(SPRING_MASS).run(rtol=1e-10)
    err = np.max(np.abs(tight["mass.z"] - spring_mass_z(tight.time)))
    assert err < 1e-8, err


def test_an_override_changes_the_run():
    r = mbd.load(SPRING_MASS, set={"bodies[mass].mass": 3.2}).run(t_end=0.5)
    assert r.time[-1] == pytest.approx(0.5, abs=1e-12)
    assert len(r) == 501
    err = np.max(np.abs(r["mass.z"] - spring_mass_z(r.time, m=3.2)))
    assert err < 5e-5 * 3.2 * G / K, err  # 2.3e-5 δ measured
    # The unchanged mass's curve is far from this one.
    assert np.max(np.abs(r["mass.z"] - spring_mass_z(r.time))) > 1e-3


def test_pendulum_period_matches_the_elliptic_integral():
    # examples/models/pendulum.ron: bar 0.5 m, 1.2 kg, I_zz 0.02509 kg m², released at 30°.
    m, d, izz, theta0 = 1.2, 0.25, 0.02509, math.radians(30.0)
    w0 = math.sqrt(m * 9.81 * d / (izz + m * d * d))
    period = 4.0 * elliptic_k(math.sin(theta0 / 2.0)) / w0
    r = mbd.load(PENDULUM, set={"solver.output_step": 1e-3}).run(t_end=2.5)
    x, t = r["rod.x"], r.time
    # Downward zero crossings of the centre's x, linearly interpolated (x'' = 0 there).
    k = np.nonzero((x[:-1] > 0) & (x[1:] <= 0))[0]
    crossings = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    assert len(crossings) == 2
    measured = crossings[1] - crossings[0]
    assert measured == pytest.approx(period, rel=1e-6), (measured, period)


def test_results_channels_and_their_errors():
    r = mbd.load(PENDULUM).run(t_end=0.1)
    assert "rod.x" in r and "nothing" not in r
    assert all(isinstance(c, str) for c in r.channels)
    assert r["rod.x"].dtype == np.float64
    with pytest.raises(KeyError, match="rod.x"):
        r["rod.xx"]
    assert r.summary["rows"] == len(r) == 11
    assert r.summary["final_state"]["time"] == pytest.approx(0.1)


def test_to_pandas_is_indexed_by_time():
    pd = pytest.importorskip("pandas")
    r = mbd.load(PENDULUM).run(t_end=0.2)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "time"
    assert list(df.columns) == r.channels[1:]
    assert df.shape == (21, len(r.channels) - 1)
    np.testing.assert_array_equal(df["rod.x"].to_numpy(), r["rod.x"])
    assert r.dataframe().equals(df)


def test_run_arguments_are_checked_like_the_cli_flags():
    m = mbd.load(PENDULUM)
    with pytest.raises(mbd.ModelError, match=r"t_end = -1.*\(0, 1e150\] s"):
        m.run(t_end=-1.0)
    with pytest.raises(mbd.ModelError, match=r"rtol = 2.*\[1e-13, 0.1\)"):
        m.run(rtol=2.0)
    with pytest.raises(mbd.ModelError, match="more than the limit of 1e8"):
        m.run(t_end=1e7)


def test_rtol_and_max_step_are_overrides_of_the_run():
    r = mbd.load(PENDULUM).run(t_end=0.1, rtol=1e-5, max_step=1e-3)
    assert r.summary["rtol"] == 1e-5
    assert r.summary["max_step_s"] == 1e-3


def test_a_failed_run_raises_with_the_time_and_keeps_the_rows():
    # mbd-model/tests/models/locking_slider_crank.ron locks at t = 0.0524 s.
    with pytest.raises(mbd.SimulationError) as info:
        mbd.load(test_model("models/locking_slider_crank.ron")).run()
    e = info.value
    assert "simulation failed" in str(e) and "t = 0.0523" in str(e)
    assert len(e.results) == 11
    assert e.results.time[-1] == pytest.approx(0.05)
    assert e.summary["status"] == "failed"


def test_the_gil_is_released_during_a_run():
    # Another Python thread goes on counting while the run is in Rust.
    counts = []
    done = threading.Event()

    def count():
        n = 0
        while not done.is_set():
            n += 1
        counts.append(n)

    t = threading.Thread(target=count)
    t.start()
    try:
        mbd.load(SPRING_MASS).run()
    finally:
        done.set()
        t.join()
    assert counts[0] > 1000


def test_spring_mass_mode_matches_the_closed_form():
    modes = mbd.load(SPRING_MASS).modes()
    assert len(modes) == modes.dof == 1
    assert modes.frequency_hz[0] == pytest.approx(math.sqrt(K / M) / (2 * math.pi), rel=1e-9)
    assert modes.damping_ratio[0] == pytest.approx(C / (2 * math.sqrt(K * M)), rel=1e-9)
    assert modes.bodies == ["mass"]
    assert modes.shapes.shape == (1, 1, 6)
    assert modes.energy_fraction.shape == (1, 1)
    # The mass moves along the guide (global z) only.
    assert abs(modes.shapes[0, 0, 2]) == pytest.approx(1.0)
    assert np.allclose(modes.shapes[0, 0, [0, 1, 3, 4, 5]], 0.0, atol=1e-9)
    s = modes.eigenvalue[0]
    assert s.imag / (2 * math.pi) == pytest.approx(modes.damped_frequency_hz[0])
    assert modes.report["operating_point"]["kind"] == "static equilibrium"


def test_modes_follow_an_override():
    modes = mbd.load(SPRING_MASS, set={"bodies[mass].mass": 3.2}).modes()
    assert modes.frequency_hz[0] == pytest.approx(math.sqrt(K / 3.2) / (2 * math.pi), rel=1e-9)


def test_modes_errors():
    m = mbd.load(SPRING_MASS)
    with pytest.raises(mbd.ModelError, match="spin= needs at_time="):
        m.modes(spin="guide")
    with pytest.raises(mbd.ModesError, match="no joint or motion"):
        m.modes(at_time=0.1, spin="nothing")


def test_ctrl_c_stops_a_run_and_keeps_its_rows():
    import os
    import signal

    # SIGINT 0.3 s into a run of 1000 s (some 20 s of work): KeyboardInterrupt, with the
    # rows done before it in its results.
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            mbd.load(PENDULUM).run(t_end=1000.0)
    finally:
        timer.cancel()
    r = info.value.results
    assert 0 < len(r) < 100001
    assert r.summary["interrupted"] is True and r.summary["status"] == "interrupted"
    assert r.time[-1] == pytest.approx(0.01 * (len(r) - 1))
