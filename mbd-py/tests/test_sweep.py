"""mbd.sweep: locally (in memory and into a results folder) and on a two-worker Dask
LocalCluster, with the command line's table."""

import io
import math

import pytest

import mbd
import mbd._sweep
from conftest import ROOT

pd = pytest.importorskip("pandas")

SWEEP = ROOT / "examples" / "sweeps" / "spring_mass.ron"
COLUMNS = [
    "index", "id", "bodies[mass].mass", "elements[spring].stiffness", "z_final",
    "mass.z:min", "mass.z:mean", "mass.z:p2p", "statistics.steps", "error", "wall_time_s",
]


def without_wall_time(table: str) -> str:
    """The table with its last column (wall_time_s, which differs run to run) dropped."""
    return "\n".join(line.rsplit(",", 1)[0] for line in table.splitlines())


@pytest.fixture(scope="module")
def local():
    return mbd.sweep(SWEEP)


def test_a_local_sweep_gives_the_cli_table_as_a_frame(local):
    assert list(local.columns) == COLUMNS
    assert len(local) == 6
    assert list(local["index"]) == list(range(6))
    assert list(local["id"]) == [f"p{k}" for k in range(6)]
    assert local["error"].isna().all()
    # The frame holds the numbers of the table text, digit for digit.
    again = pd.read_csv(io.StringIO(local.attrs["table_csv"]), dtype={"id": str, "error": str})
    pd.testing.assert_frame_equal(local, again)
    assert len(local.attrs["summaries"]) == 6
    assert local.attrs["summaries"][0]["status"] == "ok"


def test_the_first_minimum_is_the_damped_closed_form(local):
    # Released at the free length: z_min = −δ (1 + exp(−π ζ/√(1 − ζ²))), δ = m g / k,
    # ζ = c / (2 √(k m)), c = 6 N s/m; sampled every 1 ms (the error is below 1e-3 of it).
    for _, row in local.iterrows():
        m, k = row["bodies[mass].mass"], row["elements[spring].stiffness"]
        zeta = 6.0 / (2.0 * math.sqrt(k * m))
        z_min = -(m * 9.81 / k) * (1.0 + math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2)))
        assert row["mass.z:min"] == pytest.approx(z_min, rel=1e-3)


def test_a_sweep_into_a_folder_is_the_cli_run_and_resumes(tmp_path, local):
    out = tmp_path / "spring"
    first = mbd.sweep(SWEEP, out=out)
    table = (out / "table.csv").read_text()
    assert table == first.attrs["table_csv"]
    assert without_wall_time(table) == without_wall_time(local.attrs["table_csv"])
    # Run again: every point is found done; the rows (their wall times too) are read back.
    second = mbd.sweep(SWEEP, out=out)
    assert second.attrs["table_csv"] == table


def test_the_sweep_text_runs_without_its_files(tmp_path, monkeypatch, local):
    text = mbd._sweep.resolve(SWEEP)
    assert "spring_mass" in text and "SpringDamper" in text  # the model is embedded
    monkeypatch.chdir(tmp_path)  # where no model file is
    row = mbd._sweep.run_point_task(3, text)
    assert '"id":"p3"' in row
    frame = mbd.sweep(text)
    assert without_wall_time(frame.attrs["table_csv"]) == without_wall_time(
        local.attrs["table_csv"]
    )


def test_a_failed_point_is_a_row_with_its_error():
    text = SWEEP.read_text().replace("values: [0.4, 0.8, 1.6]", "values: [0.4, -0.8, 1.6]")
    text = text.replace('"../models/spring_mass.ron"', f'"{ROOT}/examples/models/spring_mass.ron"')
    frame = mbd.sweep(text)
    assert len(frame) == 6
    failed = frame[frame["error"].notna()]
    assert list(failed["bodies[mass].mass"]) == [-0.8, -0.8]
    assert all("mass" in e for e in failed["error"])
    assert frame.loc[frame["error"].isna(), "z_final"].notna().all()


def test_a_bad_sweep_file_is_a_located_model_error(tmp_path):
    bad = tmp_path / "bad.ron"
    bad.write_text('(\n    base: Model(file: "x.ron"),\n    parameters: Grd([]),\n)\n')
    with pytest.raises(mbd.ModelError) as info:
        mbd.sweep(bad)
    e = info.value
    assert (e.file, e.line) == (str(bad), 3)
    assert str(e).startswith(f"{bad}:3:{e.column}:")


def test_a_sweep_on_a_two_worker_local_cluster_matches_the_local_table(local):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        with distributed.get_task_stream(client) as stream:
            frame = mbd.sweep(SWEEP, client=client)
    # Six point tasks, spread over both worker processes.
    points = [t for t in stream.data if t["key"].startswith("run_point_task")]
    assert len(points) == 6
    assert len({t["worker"] for t in points}) == 2
    assert list(frame.columns) == COLUMNS
    assert without_wall_time(frame.attrs["table_csv"]) == without_wall_time(
        local.attrs["table_csv"]
    )
    numbers = [c for c in COLUMNS if c not in ("id", "error", "wall_time_s")]
    pd.testing.assert_frame_equal(frame[numbers], local[numbers])


def test_a_whoop_sweep_with_an_embedded_clutch_reads_back():
    # A ClutchWhoop base carrying its clutch description's text (as resolve embeds a file):
    # the resolved text must read back on a worker, with its points.
    clutch = (ROOT / "engine-models" / "models" / "clutch_220mm.ron").read_text()
    text = f"""(
        base: ClutchWhoop(clutch: (text: r#"{clutch}"#)),
        parameters: Grid([(path: "case.rpm", values: [2000.0, 3000.0])]),
        outputs: [Summary(key: "whoop_frequency_hz")],
    )"""
    resolved = mbd._sweep.resolve(text)
    assert "lever_mass" in resolved
    assert [p["values"] for p in mbd._sweep.points(resolved)] == [
        {"case.rpm": 2000.0},
        {"case.rpm": 3000.0},
    ]
