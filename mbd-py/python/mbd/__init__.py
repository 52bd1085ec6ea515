"""Multibody dynamics for engine NVH, from Python.

A thin layer over the Rust library (the native module ``mbd._mbd``): RON models loaded from a
file or a string with parameter overrides, ``check``, runs with their channels as numpy arrays
(and a pandas DataFrame when pandas is installed), modal analysis, the engine examples and
parameter sweeps (locally, or on a Dask cluster). SI units throughout; ``docs/python.md``
describes the package.

>>> import mbd
>>> model = mbd.load("examples/models/pendulum.ron", set={"bodies[rod].mass": 2.4})
>>> results = model.run(t_end=1.0)
>>> results.time.shape, results["rod.wz"].shape     # doctest: +SKIP
((101,), (101,))
"""

from __future__ import annotations

import difflib
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _mbd
from ._mbd import MbdError, ModelError, ModesError, SimulationError, clutch_whoop, flywheel_whirl
from ._sweep import sweep

__all__ = [
    "MbdError",
    "ModelError",
    "ModesError",
    "SimulationError",
    "Model",
    "Results",
    "Modes",
    "load",
    "loads",
    "clutch_whoop",
    "flywheel_whirl",
    "sweep",
]
__version__ = _mbd.__version__

#: What ``set=`` accepts: ``{"bodies[crank].mass": 2.0}``, ``["bodies[crank].mass=2.0"]``,
#: ``[("bodies[crank].mass", 2.0)]`` or one ``"PATH=VALUE"`` string.
Overrides = Union[None, str, Mapping[str, float], Iterable[Union[str, Tuple[str, float]]]]


def load(path: Union[str, "os.PathLike[str]"], set: Overrides = None) -> "Model":
    """Load the RON model file ``path`` with the parameter overrides ``set``
    (``docs/model-format.md``, "Overrides").

    Raises :class:`ModelError` whose message starts with ``file:line:column``.
    """
    return Model(_mbd.Model.load(path, set))


def loads(text: str, name: str = "<string>", set: Overrides = None) -> "Model":
    """Compile the RON model ``text`` (called ``name`` in errors) with the overrides ``set``."""
    return Model(_mbd.Model.loads(text, name, set))


class Model:
    """A compiled model. Picklable: it travels as its RON text, name and overrides."""

    def __init__(self, native: "_mbd.Model"):
        self._native = native

    # -- what it is -------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The file name it was loaded as (``"<string>"`` by default for ``loads``)."""
        return self._native.name

    @property
    def source(self) -> str:
        """The RON text as read, before the overrides."""
        return self._native.source

    @property
    def overrides(self) -> List[str]:
        """The overrides applied, as ``"PATH=VALUE"`` strings."""
        return self._native.overrides

    @property
    def bodies(self) -> List[str]:
        """The body names, in the model's order."""
        return self._native.bodies

    @property
    def end_time(self) -> float:
        """``solver.end_time``, s."""
        return self._native.end_time

    @property
    def output_step(self) -> float:
        """``solver.output_step``, s."""
        return self._native.output_step

    @property
    def rtol(self) -> float:
        """``solver.rtol``."""
        return self._native.rtol

    def with_set(self, set: Overrides) -> "Model":
        """This model with more overrides (a value named twice is an error)."""
        return Model(self._native.with_set(set))

    # -- analyses ---------------------------------------------------------------------
    def check(self) -> Dict[str, Any]:
        """What ``mbd check`` reports, as a dict.

        Keys: ``bodies`` (name, mass in kg, position in m), ``constraints`` and ``forces``
        (name, kind, equations, markers), ``n_equations``, ``dof``, ``gruebler_dof``,
        ``redundant_equations``, ``assembly_residual`` (largest abs(Φ) after position
        assembly), ``consistent`` (initial conditions found), ``error`` and ``help`` (why
        not, what to do), and ``text``: the report exactly as ``mbd check`` prints it.
        A model that cannot be assembled is reported, not raised.
        """
        return self._native.check()

    def run(
        self,
        t_end: Optional[float] = None,
        rtol: Optional[float] = None,
        max_step: Optional[float] = None,
    ) -> "Results":
        """Run from ``solver.t_start`` to ``t_end`` (s; default ``solver.end_time``).

        ``rtol`` and ``max_step`` (s) are short for the overrides ``solver.rtol`` and
        ``solver.max_step``. The GIL is released while it runs. A failed run raises
        :class:`SimulationError` (message with the simulated time and the cause) whose
        ``results`` hold the rows computed up to the failure; Ctrl-C raises
        KeyboardInterrupt with the rows done in its ``results``.
        """
        channels, rows, summary, error = self._native.run(t_end, rtol, max_step)
        results = Results(channels, rows, summary)
        if error is None:
            return results
        if isinstance(error, BaseException):
            error.results = results
            raise error
        exc = SimulationError(error)
        exc.results = results
        exc.summary = summary
        raise exc

    def modes(self, at_time: Optional[float] = None, spin: Optional[str] = None) -> "Modes":
        """Natural frequencies, damping and mode shapes (``mbd modes``).

        About the static equilibrium by default; with ``at_time`` (s) about the running
        state at that time; with ``spin`` (a joint or motion with marker I on ground) about
        the relative equilibrium in the frame turning with it. Raises :class:`ModesError`.
        """
        return Modes(self._native.modes(at_time, spin))

    def __repr__(self) -> str:
        return repr(self._native)


class Results:
    """The output rows of a run: ``time`` and every channel as numpy arrays (SI units)."""

    def __init__(self, channels: Sequence[str], rows: bytes, summary: Dict[str, Any]):
        self.channels: List[str] = list(channels)
        n = max(len(self.channels), 1)
        #: Every output row, shape (rows, channels); column k is ``channels[k]``.
        self.values: np.ndarray = np.frombuffer(rows, dtype=np.float64).reshape(-1, n).copy()
        #: The summary ``mbd run --summary`` writes (status, solver statistics, wall time,
        #: final state, largest constraint residual).
        self.summary: Dict[str, Any] = summary
        self._index = {c: k for k, c in enumerate(self.channels)}

    @property
    def time(self) -> np.ndarray:
        """Output times, s."""
        return self["time"]

    def __getitem__(self, channel: str) -> np.ndarray:
        k = self._index.get(channel)
        if k is None:
            near = difflib.get_close_matches(channel, self.channels, n=3)
            hint = f"; did you mean {', '.join(map(repr, near))}?" if near else ""
            raise KeyError(f"no channel {channel!r} in the results{hint}")
        return self.values[:, k]

    def __contains__(self, channel: object) -> bool:
        return channel in self._index

    def __len__(self) -> int:
        return self.values.shape[0]

    def to_pandas(self):
        """The rows as a pandas DataFrame indexed by ``time`` (s), one column per channel.

        Needs pandas (``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Results.to_pandas() needs pandas: pip install pandas") from e
        frame = pd.DataFrame(self.values, columns=self.channels)
        return frame.set_index("time") if "time" in self._index else frame

    dataframe = to_pandas

    def __repr__(self) -> str:
        return (
            f"Results({len(self)} rows x {len(self.channels)} channels, "
            f"status {self.summary.get('status')!r})"
        )


class Modes:
    """Modes about an operating point (the report of ``mbd modes --json``), as numpy arrays.

    Rigid-body modes first (frequency 0), then by increasing natural frequency.
    """

    def __init__(self, report: Dict[str, Any]):
        #: The full report, as ``mbd modes --json`` writes it.
        self.report: Dict[str, Any] = report
        modes = report["modes"]
        #: Warnings about what the modes are (frozen-time linearization of a moving state).
        self.warnings: List[str] = list(report.get("warnings", []))
        #: Degrees of freedom.
        self.dof: int = report["dof"]
        #: Undamped natural frequencies abs(s)/2π, Hz, shape (modes,).
        self.frequency_hz = np.array([m["frequency_hz"] for m in modes], dtype=float)
        #: Damped frequencies Im(s)/2π, Hz.
        self.damped_frequency_hz = np.array([m["damped_frequency_hz"] for m in modes], dtype=float)
        #: Damping ratios −Re(s)/abs(s).
        self.damping_ratio = np.array([m["damping_ratio"] for m in modes], dtype=float)
        #: Eigenvalues s, 1/s (one of each conjugate pair, Im s >= 0).
        self.eigenvalue = np.array(
            [complex(m["eigenvalue"]["re"], m["eigenvalue"]["im"]) for m in modes], dtype=complex
        )
        #: Whether each mode is a rigid-body freedom.
        self.rigid_body = np.array([m["rigid_body"] for m in modes], dtype=bool)
        #: The bodies of the shapes' second axis.
        self.bodies: List[str] = [b["name"] for b in modes[0]["bodies"]] if modes else []
        #: Mode shapes, shape (modes, bodies, 6): centre-of-mass translation (m, global)
        #: then rotation vector (rad, global), normalized so each mode's largest entry is 1.
        self.shapes = np.array(
            [[b["translation"] + b["rotation"] for b in m["bodies"]] for m in modes], dtype=float
        ).reshape(len(modes), len(self.bodies), 6)
        #: Kinetic-energy fraction of each body in each mode, shape (modes, bodies).
        self.energy_fraction = np.array(
            [[b["energy_fraction"] for b in m["bodies"]] for m in modes], dtype=float
        ).reshape(len(modes), len(self.bodies))

    def __len__(self) -> int:
        return len(self.frequency_hz)

    def __repr__(self) -> str:
        f = ", ".join(f"{x:.6g}" for x in self.frequency_hz[:6])
        more = ", ..." if len(self) > 6 else ""
        return f"Modes({len(self)} modes, frequency_hz=[{f}{more}])"
