"""Clutch whoop over engine speed and lever pivot stiffness, on a local Dask cluster.

Each point is the clutch-whoop run of the seed engine (seed 002 §3.6): the engine held at a
speed while the pedal is depressed, held and released, the lever's response analysed for the
whoop. The lever's pivot stiffness (N m/rad) sets its natural frequency; the whoop is loudest
where a half order of the engine speed meets it. The points run as tasks on a two-worker
LocalCluster (each task's payload: the resolved sweep text and a point index), and the whoop
intensity (the lever response within 10 % of its mode, cable end, mm) is drawn as a map.

    .venv/bin/python examples/python/whoop_sweep.py --out out/whoop-map

Build the package optimized first (`maturin develop --release -m mbd-py/Cargo.toml`, see
docs/python.md): a point takes about 5 s in the release build, about 30 s in the test build.
Writes ``table.csv`` (the sweep's table, as ``mbd sweep`` writes it) and
``whoop_intensity_map.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys
import time

import numpy as np

import mbd

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLUTCH = ROOT / "engine-models" / "models" / "clutch_220mm.ron"


def linspace_arg(text: str):
    """``FROM:TO:N`` -> (from, to, n)."""
    try:
        a, b, n = text.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected FROM:TO:N, e.g. 1500:4500:7")
    if not (n >= 1 and a > 0 and b >= a):
        raise argparse.ArgumentTypeError(f"{text!r}: expected 0 < FROM <= TO and N >= 1")
    return a, b, n


def clutch_with_given_pivot(stiffness: float) -> str:
    """The bundled clutch with its pivot given as a stiffness (N m/rad) instead of tuned to a
    frequency, so that the sweep can set ``clutch.pivot`` directly."""
    text = CLUTCH.read_text()
    tuned = re.compile(r"pivot: Tuned\(frequency_hz: [0-9.eE+-]+\)")
    if not tuned.search(text):
        sys.exit(f"{CLUTCH}: no `pivot: Tuned(frequency_hz: ...)` to replace")
    return tuned.sub(f"pivot: Given({stiffness!r})", text)


def sweep_text(rpm, stiffness, cycles: int) -> str:
    clutch = clutch_with_given_pivot(stiffness[0])
    assert '"#' not in clutch  # it goes into a raw RON string
    return f"""(
    base: ClutchWhoop(clutch: (text: r#"{clutch}"#)),
    set: ["case.cycles={cycles}"],
    parameters: Grid([
        (path: "clutch.pivot", range: ({stiffness[0]!r}, {stiffness[1]!r}, {stiffness[2]})),
        (path: "case.rpm", range: ({rpm[0]!r}, {rpm[1]!r}, {rpm[2]})),
    ]),
    outputs: [
        Summary(key: "mean_speed_rpm"),
        Summary(key: "release_lever_natural_frequency_hz"),
        Summary(key: "whoop_frequency_hz"),
        Summary(key: "whoop_intensity_mm"),
        Summary(key: "impact_force_peak_n"),
    ],
)"""


def plot(frame, path: pathlib.Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    # The grid's last axis (speed) varies fastest: rows are stiffness-major.
    rpm_axis = np.unique(frame["case.rpm"].to_numpy(dtype=float))
    k_axis = np.unique(frame["clutch.pivot"].to_numpy(dtype=float))
    n_k, n_rpm = len(k_axis), len(rpm_axis)
    intensity = frame["whoop_intensity_mm"].to_numpy(dtype=float).reshape(n_k, n_rpm)
    f_lever = frame["release_lever_natural_frequency_hz"].to_numpy(dtype=float).reshape(n_k, n_rpm)[:, 0]
    fig, ax = plt.subplots(figsize=(9, 5.5), constrained_layout=True)
    positive = intensity[np.isfinite(intensity) & (intensity > 0)]
    norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None
    mesh = ax.pcolormesh(rpm_axis, k_axis, intensity, shading="nearest", cmap="magma", norm=norm)
    bar = fig.colorbar(mesh, ax=ax)
    bar.set_label("whoop intensity: lever response within 10 % of its mode,\ncable end (mm)")
    # Where a half order of the engine speed meets the lever mode: rpm = 60 f / k.
    for k, style in [(4.0, "--"), (4.5, ":")]:
        ax.plot(60.0 * f_lever / k, k_axis, style, color="white", lw=1.2,
                label=f"order {k:g} at the lever mode")
    half = 0.5 * (rpm_axis[1] - rpm_axis[0]) if n_rpm > 1 else 50.0
    ax.set_xlim(rpm_axis[0] - half, rpm_axis[-1] + half)
    ax.set_xlabel("engine speed (rpm)")
    ax.set_ylabel("lever pivot stiffness (N m/rad)")
    ax.set_title("Clutch whoop intensity over engine speed and lever stiffness (seed 002 §3.6)")
    ax.legend(loc="upper right", fontsize=8, facecolor="0.3", labelcolor="white")
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "whoop-map")
    parser.add_argument("--rpm", type=linspace_arg, default=(2000.0, 4500.0, 6),
                        help="engine speeds FROM:TO:N, rpm (default 2000:4500:6)")
    parser.add_argument("--stiffness", type=linspace_arg, default=(600.0, 1000.0, 5),
                        help="lever pivot stiffness FROM:TO:N, N m/rad (default 600:1000:5; "
                             "the bundled clutch's 260 Hz tuning is about 786)")
    parser.add_argument("--cycles", type=int, default=2, help="engine cycles held (default 2)")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    args = parser.parse_args()
    if not 1 <= args.cycles <= 1000:
        parser.error("--cycles: expected 1 to 1000")
    if not 1 <= args.workers <= 64:
        parser.error("--workers: expected 1 to 64")

    from dask.distributed import Client, LocalCluster

    args.out.mkdir(parents=True, exist_ok=True)
    spec = sweep_text(args.rpm, args.stiffness, args.cycles)
    n = args.rpm[2] * args.stiffness[2]
    print(f"{n} points on {args.workers} worker processes ...", flush=True)
    start = time.perf_counter()
    with LocalCluster(n_workers=args.workers, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        frame = mbd.sweep(spec, client=client)
    wall = time.perf_counter() - start
    (args.out / "table.csv").write_text(frame.attrs["table_csv"])
    failed = frame["error"].notna().sum()
    print(f"{n} points in {wall:.1f} s wall ({failed} failed); the sum of the runs' own "
          f"times {frame['wall_time_s'].sum():.1f} s")
    if failed:
        print(frame.loc[frame["error"].notna(), ["id", "error"]].to_string(), file=sys.stderr)
    plot(frame, args.out / "whoop_intensity_map.png")
    print(f"table.csv and whoop_intensity_map.png in {args.out}")
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
