"""Parameter sweeps (the schema of ``mbd sweep``, ``docs/sweeps.md``) on this machine or on a
Dask cluster (``docs/python.md``, "Sweeps on Dask").

What travels to a worker is text: the resolved sweep spec (the sweep with its base's model,
engine or clutch description embedded) and a point's index; what comes back is the point's
row as JSON. No file needs to be on a shared disk.
"""

from __future__ import annotations

import io
import json
import os
from typing import Any, List, Optional, Union

from . import _mbd


def resolve(spec: Union[str, "os.PathLike[str]"]) -> str:
    """The resolved RON text of a sweep: ``spec`` is a sweep file's path, or the sweep's RON
    text (its ``file`` entries relative to the working directory)."""
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and _looks_like_path(spec)):
        return _mbd.sweep_resolve(path=os.fspath(spec))
    return _mbd.sweep_resolve(text=spec)


def _looks_like_path(text: str) -> bool:
    # RON text has a parenthesis or a newline; a file name has neither, or exists.
    return "\n" not in text and ("(" not in text or os.path.exists(text))


def points(spec: Union[str, "os.PathLike[str]"]) -> List[dict]:
    """The points of a sweep: ``index``, ``id`` and the parameter ``values`` ({path: value})."""
    text = resolve(spec)
    return [
        {"index": i, "id": pid, "values": dict(values)}
        for i, pid, values in _mbd.sweep_points(text)
    ]


def run_point_task(index: int, spec: str) -> str:
    """Run point ``index`` of the resolved sweep text ``spec``: its row as JSON (a failed run
    is a row with its ``error``). This is the task a Dask worker runs."""
    return _mbd.sweep_run_point(spec, index)


def sweep(
    spec: Union[str, "os.PathLike[str]"],
    client: Any = None,
    *,
    threads: Optional[int] = None,
    out: Union[None, str, "os.PathLike[str]"] = None,
):
    """Run a sweep and return its table as a pandas DataFrame.

    ``spec``: a sweep file's path or its RON text. Without ``client`` the points run on this
    machine's cores (``threads`` of them, all by default; with ``out``, into that results
    folder as ``mbd sweep --out`` does, resumable). With a ``dask.distributed.Client`` each
    point is a task on the cluster, its payload the resolved spec text and the point index.

    The frame has the columns of ``mbd sweep``'s ``table.csv`` (``index``, ``id``, the
    parameters, the outputs, ``error``, ``wall_time_s``) with the same numbers; its
    ``attrs`` hold ``table_csv`` (that table's text, byte for byte the command line's format),
    ``spec`` (the resolved spec) and ``summaries`` (each point's run summary, by index).
    """
    import pandas as pd

    text = resolve(spec)
    if client is None:
        if out is not None:
            rows = _mbd.sweep_run_into(text, os.fspath(out), threads)
        else:
            rows = _mbd.sweep_run_local(text, threads)
    else:
        if out is not None or threads is not None:
            raise ValueError("out= and threads= are for a local sweep; the cluster has its workers")
        rows = _run_on_dask(client, text)
    table = _mbd.sweep_table_csv(text, rows)
    frame = pd.read_csv(io.StringIO(table), dtype={"id": str, "error": str})
    parsed = sorted((json.loads(r) for r in rows), key=lambda r: r["index"])
    frame.attrs["table_csv"] = table
    frame.attrs["spec"] = text
    frame.attrs["summaries"] = [r.get("summary") for r in parsed]
    return frame


def _run_on_dask(client: Any, text: str) -> List[str]:
    """Every point of the resolved sweep ``text`` as a task on ``client``'s cluster."""
    indices = [i for i, _, _ in _mbd.sweep_points(text)]
    # The spec goes to the workers once, not once per task.
    spec_future = client.scatter(text, broadcast=True, hash=True)
    futures = client.map(run_point_task, indices, spec=spec_future, pure=False)
    try:
        return client.gather(futures)
    except BaseException:
        client.cancel(futures)
        raise
