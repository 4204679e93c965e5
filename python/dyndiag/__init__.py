"""dyndiag: diagnostic tools for real-time control systems, from Python.

The package mirrors the library crates of dyndiag (not the command line): the same plant files,
bank designs, simulated runs, Monte Carlo campaigns, path covers and parallel models, computed by
the same Rust code, and the same documents the command line writes (``results.json``,
``dyndiag.paths.v1``, ``dyndiag.parallel-model.v1``, ``dyndiag.localisation.v1``).

Dynamic units (functional diagnosis with banks of observers)::

    import dyndiag
    plant = dyndiag.Plant.load("examples/dc-motor/motor.toml")
    banks = plant.design()                       # per bank: kind, poles, gains, envelope widths
    run = plant.simulate(seed=1)                 # t, u, y, x, truth as NumPy arrays
    frame = plant.simulate(seed=1, as_dataframe=True)   # the columns of `dyndiag simulate --csv`
    cells = plant.evaluate(runs=100, seed=1)     # the cells of results.json as a DataFrame

A plant can also be built from matrices, or from a ``control.StateSpace``
(:meth:`Plant.from_state_space`, :meth:`Plant.from_statespace`): the package writes the text of a
plant file (:func:`to_toml`) and reads it as any other, so everything is checked as in a file.

Software (test-based diagnosis of the information graph)::

    graph = dyndiag.Graph.load("examples/auv/software.toml")
    graph.paths()["paths"]                       # the minimum path cover
    model = graph.synthesize()                   # chains, tests, references
    model.verify()["missed"]                     # 0: every detectable fault is detected
    model.localise([0, 1, 2])                    # which exchange failed?

Errors are :class:`DyndiagError` (a plant or graph file's problems :class:`PlantFileError` and
:class:`GraphFileError`, with ``file:line:column`` messages and a ``diagnostics`` list).
"""

from __future__ import annotations

import json
import os
import re
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np

from . import _dyndiag
from ._dyndiag import DyndiagError, GraphFileError, PlantFileError
from ._toml import to_toml

if TYPE_CHECKING:  # pragma: no cover
    import pandas  # type: ignore[import-untyped]

__all__ = [
    "DyndiagError",
    "PlantFileError",
    "GraphFileError",
    "Plant",
    "Simulation",
    "Graph",
    "Model",
    "results_dataframe",
    "to_toml",
    "__version__",
]

__version__: str = _dyndiag.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - pandas is installed for the tests
        raise ImportError("a DataFrame needs pandas: pip install pandas") from e
    return pandas


def _has_pandas() -> bool:
    try:
        import pandas  # noqa: F401
    except ImportError:  # pragma: no cover
        return False
    return True


# ---------------------------------------------------------------------------------------------
# Plants
# ---------------------------------------------------------------------------------------------

_ENTRY = re.compile(r"^\s*([ABCEFGH])\s*\[\s*(\d+)\s*\](?:\s*\[\s*(\d+)\s*\])?\s*$")
_PAPER_NAME = {"F": "A", "G": "B", "H": "C"}


def _matrix(name: str, value: Any, rows: int, cols: Optional[int] = None) -> list[list[Any]]:
    """A matrix as rows of entries (numbers as floats, expression strings kept)."""
    arr = np.asarray(value, dtype=object)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        # one row for C (and D) of one output, one column for B (and E) of one input
        arr = arr.reshape(1, -1) if name in ("C", "D") else arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a matrix, got an array of {arr.ndim} dimensions")
    if arr.shape[0] != rows or (cols is not None and arr.shape[1] != cols):
        want = f"{rows} × {cols}" if cols is not None else f"{rows} rows"
        raise ValueError(f"{name}: has shape {arr.shape[0]} × {arr.shape[1]}, expected {want}")

    def entry(x: Any) -> Any:
        if isinstance(x, str):
            return x
        if isinstance(x, complex) or np.iscomplexobj(x):
            if complex(x).imag != 0:
                raise ValueError(f"{name}: complex entry {x!r}")
            x = complex(x).real
        return float(x)

    return [[entry(x) for x in row] for row in arr.tolist()]


def _names(given: Optional[Sequence[str]], count: int, prefix: str, what: str) -> Optional[list[str]]:
    if given is None:
        return None if count == 1 else [f"{prefix}{i}" for i in range(count)]
    names = [str(x) for x in given]
    if len(names) != count:
        raise ValueError(f"{what}: {len(names)} names for {count} {what}")
    return names


def _control_labels(labels: Sequence[str], prefix: str) -> Optional[list[str]]:
    """python-control's labels, unless they are its defaults (``u[0]``, …)."""
    labels = list(labels)
    if all(lab == f"{prefix}[{i}]" for i, lab in enumerate(labels)):
        return None
    return labels


@dataclass
class Simulation:
    """One simulated run and every observer of the banks (:meth:`Plant.simulate`).

    Row ``k`` of every array is the sample at ``t[k]``: the inputs ``u`` (K × p), the measured
    outputs ``y`` (K × q), the true state ``x`` (K × n) and the true hypothesis ``truth`` (indices
    into ``hypotheses``). ``columns`` holds the columns of ``dyndiag simulate --csv`` in its order
    (numbers as float arrays, verdicts as bool arrays, names as arrays of str; a bank's decision
    is ``""`` before its first decision instant). ``banks`` has per bank its decision counts and
    its decision instants ``(k, decided, truth)`` (decided None: undetermined).
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    x: np.ndarray
    truth: np.ndarray
    hypotheses: list[str]
    columns: dict[str, np.ndarray]
    banks: list[dict[str, Any]]
    fault: Optional[str]
    seed: int
    disturbance_scale: float
    sample_time: float
    noise_outside: int

    @property
    def truth_names(self) -> np.ndarray:
        """The true hypothesis of each sample, by name (the CSV's ``truth`` column)."""
        return self.columns["truth"]

    def to_dataframe(self) -> "pandas.DataFrame":
        """The columns of ``dyndiag simulate --csv`` as a DataFrame, in the CSV's order."""
        pd = _pandas()
        return pd.DataFrame({k: v for k, v in self.columns.items()}, columns=list(self.columns))


def results_dataframe(results: Mapping[str, Any]) -> "pandas.DataFrame":
    """The cells of a campaign's results (``results.json``) as a DataFrame: one row per bank and
    cell, the cell's fields as columns (nested ones flattened: ``latency.mean``,
    ``fault_free.rate``; ``ci95`` and ``per_fault`` kept as lists); the other fields of the
    results (format, seed, runs, warnings, protocol, timing) in ``DataFrame.attrs``."""
    pd = _pandas()
    frame = pd.json_normalize(list(results["cells"]), sep=".", max_level=1)
    frame.attrs.update({k: v for k, v in results.items() if k != "cells"})
    return frame


class Plant:
    """A dynamic unit read from a plant file (``docs/plant-format.md``): its model, uncertainty,
    fault hypotheses and banks of observers.

    Build one with :meth:`load`, :meth:`from_toml`, :meth:`from_state_space` or
    :meth:`from_statespace`.
    """

    __slots__ = ("_native", "_toml")

    def __init__(self, native: _dyndiag.Plant, toml: Optional[str] = None) -> None:
        self._native = native
        self._toml = toml

    # -- construction ------------------------------------------------------------------------

    @classmethod
    def load(cls, path: PathLike) -> "Plant":
        """Read a plant file. Its problems raise :class:`PlantFileError`, one
        ``file:line:column: error: key: message`` line each, as the command line prints them."""
        return cls(_dyndiag.Plant.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "plant.toml") -> "Plant":
        """Read a plant from the text of a plant file; ``name`` is the file name its errors give
        (and a recorded input's CSV file is found relative to its folder)."""
        return cls(_dyndiag.Plant.from_toml(text, name), text)

    @classmethod
    def from_state_space(
        cls,
        A: Any,
        B: Any,
        C: Any,
        D: Any = None,
        dt: Optional[float] = None,
        *,
        input: Mapping[str, Any],
        noise: Mapping[str, Any],
        duration: float,
        sample_time: Optional[float] = None,
        E: Any = None,
        disturbances: Optional[Sequence[Mapping[str, Any]]] = None,
        initial: Optional[Mapping[str, Any]] = None,
        faults: Optional[Sequence[Mapping[str, Any]]] = None,
        banks: Optional[Sequence[Mapping[str, Any]]] = None,
        poles: Optional[Sequence[float]] = None,
        parameters: Optional[Mapping[str, float]] = None,
        states: Optional[Sequence[str]] = None,
        inputs: Optional[Sequence[str]] = None,
        outputs: Optional[Sequence[str]] = None,
        name: str = "plant",
        description: Optional[str] = None,
        file_name: str = "plant.toml",
    ) -> "Plant":
        """A plant from its matrices, ẋ = A x + B u + E w, y = C x + D u + v (with ``dt``: the
        discrete-time x_{k+1} = A x_k + …, sampled every ``dt`` seconds).

        The plant is written as the text of a plant file (:attr:`toml`) and read by the library,
        so that it is checked as a file is and its errors name a line of that text. The other
        parts of the file are given as Python values in the file's own terms
        (``docs/plant-format.md``):

        - ``input``: the input signal, e.g. ``{"kind": "sine", "amplitude": 4.0, "frequency":
          0.2}``; for several inputs a dict of such dicts by input name;
        - ``noise``: ``{"sigma": …, "bandwidth": …, "k": …}`` (per output name for several);
        - ``duration`` and ``sample_time`` (s; ``sample_time`` defaults to ``dt``);
        - ``E`` and ``disturbances`` (a list of ``{"name": …, "harmonics": [{"amplitude": …,
          "period": …}, …]}``, one per column of E);
        - ``initial``: ``{"lo": […], "hi": […]}`` (default: the zero state exactly);
        - ``faults``: a list of fault hypotheses, e.g. ``{"name": "R", "deviations": {"A[0][0]":
          "+10%"}, "switching": {…}}`` or ``{"name": "bias", "additive": {"kind":
          "sensor-bias", "size": 0.05}, "switching": {…}}``. A deviation may name a parameter of
          ``parameters`` or an entry of a matrix, ``"A[i][j]"``, ``"B[i][j]"``, ``"C[i][j]"``,
          ``"E[i][j]"`` (0-based; F, G, H are the same matrices): that entry becomes a parameter
          of its own (``A_i_j``) with its value as nominal value;
        - ``banks``: a list of banks, e.g. ``{"name": "residual", "kind": "luenberger",
          "decision": {"rule": "smallest-residual", "window": 0.2, "guard": 1.0,
          "decide_every": 0.1}}``, and ``poles``, the default poles of their observers;
        - ``parameters``: named parameters that string entries of the matrices may use;
        - ``states``, ``inputs``, ``outputs``: names (default ``x0…``; ``u``/``y`` for one
          input/output, else ``u0…``/``y0…``).
        """
        a = _matrix("A", A, np.shape(A)[0] if np.ndim(A) == 2 else 1)
        n = len(a)
        if any(len(r) != n for r in a):
            raise ValueError(f"A: must be square, has shape {n} × {len(a[0])}")
        b = _matrix("B", B, n)
        p = len(b[0])
        c = _matrix("C", C, np.shape(C)[0] if np.ndim(C) == 2 else 1, n)
        q = len(c)
        d = None
        if D is not None:
            d = _matrix("D", D, q, p)
            if all(x == 0.0 for row in d for x in row):
                d = None
        e = None
        if E is not None:
            e = _matrix("E", E, n)
        params: dict[str, Any] = {k: float(v) for k, v in (parameters or {}).items()}
        matrices = {"A": a, "B": b, "C": c, "E": e}

        entry_parameters: dict[tuple[str, int, int], str] = {}

        def entry_parameter(key: str) -> Optional[str]:
            """The parameter of a matrix entry named by a deviation (``"A[0][0]"``), made once."""
            m = _ENTRY.match(key)
            if not m:
                return None
            letter = _PAPER_NAME.get(m.group(1), m.group(1))
            i = int(m.group(2))
            j = int(m.group(3)) if m.group(3) is not None else 0
            if (letter, i, j) in entry_parameters:
                return entry_parameters[(letter, i, j)]
            mat = matrices.get(letter)
            if mat is None or i >= len(mat) or j >= len(mat[0]):
                raise ValueError(f"faults: deviation of {key!r}: no such entry")
            value = mat[i][j]
            if isinstance(value, str):
                raise ValueError(
                    f"faults: deviation of {key!r}: the entry is the expression {value!r}; "
                    "deviate its parameters instead"
                )
            pname = f"{letter}_{i}_{j}"
            while pname in params:
                pname += "_"
            params[pname] = value
            mat[i][j] = pname
            entry_parameters[(letter, i, j)] = pname
            return pname

        fault_list = []
        for f in faults or []:
            f = dict(f)
            if "deviations" in f and f["deviations"] is not None:
                devs = {}
                for k, v in dict(f["deviations"]).items():
                    devs[entry_parameter(k) or k] = v
                f["deviations"] = devs
            fault_list.append(f)

        if sample_time is None:
            if dt is None:
                raise ValueError("sample_time: required for a continuous model (dt is None)")
            sample_time = dt
        model: dict[str, Any] = {"A": a, "B": b, "C": c}
        if d is not None:
            model["D"] = d
        if e is not None:
            model["E"] = e
        if dt is not None:
            model["dt"] = float(dt)
        doc: dict[str, Any] = {
            "name": name,
            "description": description,
            "states": list(states) if states is not None else [f"x{i}" for i in range(n)],
            "inputs": _names(inputs, p, "u", "inputs"),
            "outputs": _names(outputs, q, "y", "outputs"),
            "parameters": params or None,
            "model": model,
            "input": dict(input),
            "disturbances": [dict(x) for x in disturbances] if disturbances else None,
            "noise": dict(noise),
            "initial": dict(initial) if initial is not None else {"lo": [0.0] * n, "hi": [0.0] * n},
            "faults": fault_list or None,
            "simulation": {"sample_time": float(sample_time), "duration": float(duration)},
            "observers": {"poles": [float(x) for x in poles]} if poles is not None else None,
            "banks": [dict(x) for x in banks] if banks else None,
        }
        return cls.from_toml(to_toml(doc), file_name)

    @classmethod
    def from_statespace(cls, sys: Any, **kwargs: Any) -> "Plant":
        """A plant from a ``control.StateSpace`` (python-control): its A, B, C, D and dt, and its
        state, input and output labels unless they are python-control's defaults. The other
        arguments are those of :meth:`from_state_space`. A discrete system must have a numeric
        ``dt`` (``dt=True``, an unspecified sample time, is refused unless ``dt=`` is given)."""
        dt = kwargs.pop("dt", None)
        if dt is None:
            sdt = getattr(sys, "dt", 0)
            if sdt is True:
                raise ValueError(
                    "the StateSpace is discrete with an unspecified sample time (dt=True): give dt=…"
                )
            if sdt not in (None, 0, False):
                dt = float(sdt)
        for key, attr, prefix in (
            ("states", "state_labels", "x"),
            ("inputs", "input_labels", "u"),
            ("outputs", "output_labels", "y"),
        ):
            if key not in kwargs and hasattr(sys, attr):
                labels = _control_labels(getattr(sys, attr), prefix)
                if labels is not None:
                    kwargs[key] = labels
        return cls.from_state_space(
            np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D), dt, **kwargs
        )

    # -- what the plant is -------------------------------------------------------------------

    @property
    def toml(self) -> str:
        """The text of the plant file (for a plant built from Python values, the text written)."""
        if self._toml is None:
            with open(self.file, encoding="utf-8") as f:
                self._toml = f.read()
        return self._toml

    @property
    def name(self) -> str:
        """The plant's name."""
        return self._native.name

    @property
    def description(self) -> str:
        """The plant's description."""
        return self._native.description

    @property
    def file(self) -> str:
        """The file the plant was read from (as given; ``name`` of :meth:`from_toml`)."""
        return self._native.file

    @property
    def states(self) -> list[str]:
        """The states' names (n of them)."""
        return self._native.states

    @property
    def n(self) -> int:
        """The number of states."""
        return len(self._native.states)

    @property
    def inputs(self) -> list[str]:
        """The inputs' names."""
        return self._native.inputs

    @property
    def outputs(self) -> list[str]:
        """The outputs' names."""
        return self._native.outputs

    @property
    def faults(self) -> list[str]:
        """The fault hypotheses' names, in file order."""
        return self._native.faults

    @property
    def banks(self) -> dict[str, str]:
        """The banks of observers: name → kind, in file order."""
        return dict(self._native.banks_and_kinds)

    @property
    def parameters(self) -> dict[str, float]:
        """The parameters and their nominal values, in file order."""
        return dict(self._native.parameters)

    @property
    def sample_time(self) -> float:
        """The sample time, s."""
        return self._native.sample_time

    @property
    def duration(self) -> float:
        """The duration of a run, s."""
        return self._native.duration

    @property
    def dt(self) -> Optional[float]:
        """The sample time of a discrete-time model; None for a continuous one."""
        return self._native.dt

    def hypotheses(self) -> list[str]:
        """The hypotheses every bank has an observer for: ``nominal``, then the faults."""
        return self._native.hypotheses()

    def matrices(
        self, fault: Optional[str] = None, fault_size: Optional[float] = None
    ) -> dict[str, np.ndarray]:
        """The matrices ``A`` (F), ``B`` (G), ``C`` (H), ``D``, ``E`` at the nominal parameters,
        or under hypothesis ``fault`` with its relative deviations at ``fault_size`` (as written
        when None)."""
        m = self._native.matrices(fault, fault_size)
        n, p, q = self.n, len(self.inputs), len(self.outputs)
        shapes = {"A": (n, n), "B": (n, p), "C": (q, n), "D": (q, p)}
        out = {k: np.array(m[k], dtype=float).reshape(shape) for k, shape in shapes.items()}
        disturbances = len(m["E"][0]) if m["E"] else 0
        out["E"] = np.array(m["E"], dtype=float).reshape(n, disturbances)
        return out

    def to_statespace(self, fault: Optional[str] = None, fault_size: Optional[float] = None) -> Any:
        """The model (A, B, C, D, and dt for a discrete one) as a ``control.StateSpace``, with the
        plant's state, input and output names (the disturbance input E is left out)."""
        import control  # type: ignore[import-untyped]

        m = self.matrices(fault, fault_size)
        return control.ss(
            m["A"], m["B"], m["C"], m["D"], self.dt if self.dt is not None else 0,
            states=self.states, inputs=self.inputs, outputs=self.outputs, name=self.name,
        )

    # -- banks, runs, campaigns --------------------------------------------------------------

    def design(
        self, fault_size: Optional[float] = None, disturbance_scale: float = 1.0
    ) -> dict[str, dict[str, Any]]:
        """Every bank designed as ``dyndiag design`` designs it (the hypotheses at ``fault_size``,
        as written when None; the disturbance bounds at ``disturbance_scale``).

        Per bank name, a dict:

        - ``kind``: ``luenberger``, ``interval``, ``tang-interval`` or ``kalman``;
        - ``hypotheses``: the names of the hypotheses its observers are for, in order;
        - ``poles``: the continuous-time design poles (empty for a Kalman bank) and
          ``discrete_poles``, e^(λh);
        - ``gains`` (where the kind has a constant gain): per hypothesis the n × q gain L as an
          array (row i corrects state i by every output), or None (a frozen sensor's hypothesis);
        - ``half_widths`` and ``widest_half_width`` (where the kind has envelopes): per hypothesis
          the steady-state half-width of each output's envelope (an array) and the widest;
        - ``models``: per hypothesis the sampled model's ``A`` and ``B``;
        - ``tuned``: the value chosen for a setting written ``"tune"`` (None: not tuned);
        - ``description``: what ``dyndiag design`` prints of the bank's observers.
        """
        out: dict[str, dict[str, Any]] = {}
        for b in self._native.design(fault_size, disturbance_scale):
            name = b.pop("name")
            b["poles"] = np.array(b["poles"], dtype=float)
            b["discrete_poles"] = np.array(b["discrete_poles"], dtype=float)
            if "gains" in b:
                b["gains"] = [None if g is None else np.array(g, dtype=float) for g in b["gains"]]
            if "half_widths" in b:
                b["half_widths"] = [
                    None if w is None else np.array(w, dtype=float) for w in b["half_widths"]
                ]
            b["models"] = [
                {k: np.array(v, dtype=float) for k, v in m.items()} for m in b["models"]
            ]
            out[name] = b
        return out

    def simulate(
        self,
        seed: int = 1,
        fault: Optional[str] = None,
        fault_size: Optional[float] = None,
        disturbance_scale: float = 1.0,
        duration: Optional[float] = None,
        bank: Optional[str] = None,
        as_dataframe: bool = False,
    ) -> Union[Simulation, "pandas.DataFrame"]:
        """One simulated run with every observer of the banks, as ``dyndiag simulate``.

        ``fault``: the fault hypothesis that switches in the true system; None (default) is the
        first of the file, as on the command line, ``"none"`` none. ``fault_size`` scales its
        relative deviations (as written when None), ``disturbance_scale`` every disturbance
        amplitude (and the interval observers' bounds), ``duration`` replaces the file's, and
        ``bank`` runs that bank alone. The same seed gives the same run as ``dyndiag simulate
        --seed``.

        Returns a :class:`Simulation` (NumPy arrays), or with ``as_dataframe=True`` a DataFrame
        whose columns are those of ``dyndiag simulate --csv``, value for value.
        """
        r = self._native.simulate(seed, fault, fault_size, disturbance_scale, duration, bank)
        columns: dict[str, np.ndarray] = {}
        for k, v in r["columns"].items():
            if v and isinstance(v[0], bool):
                columns[k] = np.array(v, dtype=bool)
            elif v and isinstance(v[0], str):
                columns[k] = np.array(v, dtype=object)
            else:
                columns[k] = np.array(v, dtype=float)
        samples = len(r["t"])
        sim = Simulation(
            t=np.array(r["t"], dtype=float),
            u=np.array(r["u"], dtype=float).reshape(samples, len(self.inputs)),
            y=np.array(r["y"], dtype=float).reshape(samples, len(self.outputs)),
            x=np.array(r["x"], dtype=float).reshape(samples, self.n),
            truth=np.array(r["truth"], dtype=np.int64),
            hypotheses=r["hypotheses"],
            columns=columns,
            banks=r["banks"],
            fault=r["fault"],
            seed=r["seed"],
            disturbance_scale=r["disturbance_scale"],
            sample_time=r["sample_time"],
            noise_outside=r["noise_outside"],
        )
        return sim.to_dataframe() if as_dataframe else sim

    def evaluate_results(
        self,
        runs: int = 200,
        seed: int = 1,
        fault_sizes: Iterable[float] = (0.1, 0.5, 1.0),
        disturbance_scales: Iterable[float] = (0.1, 0.5, 1.0),
        threads: Optional[int] = None,
        fault_free_runs: int = 50,
        tuning_runs: int = 20,
        progress: Optional[Callable[[int, int], Any]] = None,
    ) -> dict[str, Any]:
        """The Monte Carlo campaign of every bank, as ``dyndiag evaluate``: the document of its
        ``results.json`` (``dyndiag.evaluation.v2``) as Python objects, equal to the file for the
        same arguments but for ``timing``.

        ``runs`` per cell and fault hypothesis, ``fault_free_runs`` per cell, ``tuning_runs`` for
        settings written ``"tune"``; the grid of ``fault_sizes`` × ``disturbance_scales``;
        ``threads`` workers (default: every core; the results do not depend on it).
        ``progress(done, total)`` is called as runs finish. What the plan finds questionable
        (a deviation that zeroes a parameter) is warned about (:class:`UserWarning`) and kept in
        ``warnings``."""
        text, notes = self._native.evaluate(
            runs, seed, [float(x) for x in fault_sizes], [float(x) for x in disturbance_scales],
            threads, fault_free_runs, tuning_runs, progress,
        )
        for w in notes:
            warnings.warn(w, UserWarning, stacklevel=2)
        results: dict[str, Any] = json.loads(text)
        return results

    def evaluate(
        self,
        runs: int = 200,
        seed: int = 1,
        fault_sizes: Iterable[float] = (0.1, 0.5, 1.0),
        disturbance_scales: Iterable[float] = (0.1, 0.5, 1.0),
        threads: Optional[int] = None,
        fault_free_runs: int = 50,
        tuning_runs: int = 20,
        progress: Optional[Callable[[int, int], Any]] = None,
        as_dataframe: Optional[bool] = None,
    ) -> Union["pandas.DataFrame", list[dict[str, Any]]]:
        """The campaign of :meth:`evaluate_results` as a table of its cells: a DataFrame
        (:func:`results_dataframe`: one row per bank and cell, the rest of ``results.json`` in
        ``attrs``) when pandas is importable, else the list of cells as dicts; ``as_dataframe``
        True or False asks for one or the other."""
        results = self.evaluate_results(
            runs, seed, fault_sizes, disturbance_scales, threads, fault_free_runs, tuning_runs,
            progress,
        )
        if as_dataframe is None:
            as_dataframe = _has_pandas()
        if as_dataframe:
            return results_dataframe(results)
        cells: list[dict[str, Any]] = results["cells"]
        return cells

    def __repr__(self) -> str:
        return repr(self._native)


# ---------------------------------------------------------------------------------------------
# Graphs and parallel models
# ---------------------------------------------------------------------------------------------


class Graph:
    """An information graph: the modules of the software, its inputs and outputs, and the
    exchanges between modules (``docs/information-graph.md``)."""

    __slots__ = ("_native",)

    def __init__(self, native: _dyndiag.Graph) -> None:
        self._native = native

    @classmethod
    def load(cls, path: PathLike) -> "Graph":
        """Read a graph file: Graphviz DOT if its name ends in ``.dot`` or ``.gv``, TOML
        otherwise. Its problems raise :class:`GraphFileError`."""
        return cls(_dyndiag.Graph.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "graph.toml") -> "Graph":
        """Read a graph from TOML text (``inputs``, ``outputs``, ``edges``, optional ``modules``)."""
        return cls(_dyndiag.Graph.from_toml(text, name))

    @classmethod
    def from_dot(cls, text: str, name: str = "graph.dot") -> "Graph":
        """Read a graph from DOT text (``role=input`` / ``role=output`` node attributes)."""
        return cls(_dyndiag.Graph.from_dot(text, name))

    @classmethod
    def from_edges(
        cls, inputs: Sequence[str], outputs: Sequence[str], edges: Iterable[tuple[str, str]]
    ) -> "Graph":
        """A graph from its input and output modules and its exchanges ``(from, to)``."""
        pairs = [(str(a), str(b)) for a, b in edges]
        return cls(_dyndiag.Graph.from_edges(list(inputs), list(outputs), pairs))

    @property
    def file(self) -> str:
        """The file the graph was read from (as given)."""
        return self._native.file

    @property
    def modules(self) -> list[str]:
        """The modules' names."""
        return self._native.modules

    @property
    def inputs(self) -> list[str]:
        """The input modules (they receive external data)."""
        return self._native.inputs

    @property
    def outputs(self) -> list[str]:
        """The output modules (their results leave the system)."""
        return self._native.outputs

    @property
    def edges(self) -> list[tuple[str, str]]:
        """The exchanges ``(from, to)``."""
        return self._native.edges

    def paths(self, max_length: Optional[int] = None) -> dict[str, Any]:
        """The minimum set of computational paths covering every exchange, as the
        ``dyndiag.paths.v1`` document of ``dyndiag paths --json`` (``paths``: module names per
        path; ``lower_bound`` and ``certificate``: the proof of minimality). With ``max_length``
        a cover by paths of at most that many modules, with its proven lower bound."""
        doc: dict[str, Any] = json.loads(self._native.paths(max_length))
        return doc

    def synthesize(
        self, link_dim: int = 1, word_bits: int = 1, seed: int = 1, max_length: Optional[int] = None
    ) -> "Model":
        """The parallel model over the graph's paths (as ``dyndiag synth``): one chain of GF(2)
        links of dimension ``link_dim`` per path, ``word_bits`` bits per test word, drawn from
        ``seed``; with ``max_length``, over paths of at most that many modules."""
        return Model(self._native.synthesize(link_dim, word_bits, seed, max_length))

    def __repr__(self) -> str:
        return repr(self._native)


class Model:
    """A parallel model: chains of linear dynamic links over GF(2), one per computational path,
    with tests and reference responses that detect every addressing fault of the exchanges
    (``docs/parallel-model.md``)."""

    __slots__ = ("_native",)

    def __init__(self, native: _dyndiag.Model) -> None:
        self._native = native

    @classmethod
    def load(cls, path: PathLike) -> "Model":
        """Read a model file (``dyndiag.parallel-model.v1``, as ``dyndiag synth --json`` writes)."""
        return cls(_dyndiag.Model.load(os.fspath(path)))

    @classmethod
    def from_json(cls, text: str, name: str = "model.json") -> "Model":
        """Read a model from its JSON text."""
        return cls(_dyndiag.Model.from_json(text, name))

    @property
    def file(self) -> str:
        """The model file, or the graph file the model was synthesised from."""
        return self._native.file

    @property
    def chains(self) -> int:
        """The number of chains (one per computational path)."""
        return self._native.chains

    def document(self) -> dict[str, Any]:
        """The model as the ``dyndiag.parallel-model.v1`` document of ``dyndiag synth --json``."""
        doc: dict[str, Any] = json.loads(self._native.to_json())
        return doc

    def to_json(self) -> str:
        """The ``dyndiag.parallel-model.v1`` document as JSON text (compact)."""
        return self._native.to_json()

    def save(self, path: PathLike) -> None:
        """Write the ``dyndiag.parallel-model.v1`` document to ``path`` (readable by ``dyndiag
        verify``, ``localise`` and ``render``)."""
        with open(path, "w", encoding="utf-8") as f:
            json.dump(self.document(), f, indent=2)
            f.write("\n")

    def verify(self, check: bool = False) -> dict[str, Any]:
        """Fault-simulate the model against its tests, as ``dyndiag verify``: the summary of
        ``dyndiag verify --json`` (faults, detected, undetectable, missed, per kind, …). With
        ``check``, a missed detectable fault or a reference that is not the fault-free response
        raises :class:`DyndiagError`, as the command exits 1."""
        text, mismatches = self._native.verify()
        summary: dict[str, Any] = json.loads(text)
        if check and mismatches:
            raise DyndiagError(
                f"verification failed: {len(mismatches)} references are not the fault-free responses"
            )
        if check and summary["missed"] > 0:
            raise DyndiagError(
                f"verification failed: {summary['missed']} detectable faults are detected by no test"
            )
        return summary

    def localise(self, failed_chains: Iterable[int]) -> dict[str, Any]:
        """The exchanges and modules whose failure fails exactly ``failed_chains`` (the chains
        whose tests failed), as ``dyndiag localise --failed … --json``
        (``dyndiag.localisation.v1``: ``edges``, ``modules``, and ``partial``: exchanges that
        explain part of the syndrome)."""
        doc: dict[str, Any] = json.loads(self._native.localise([int(c) for c in failed_chains]))
        return doc

    def resolution(self) -> dict[str, Any]:
        """How well single exchange faults are told apart: ``edges``, ``unique`` (told apart by
        their chain signature), ``largest`` and the ambiguity ``groups`` (largest first)."""
        return self._native.resolution()

    def __repr__(self) -> str:
        return repr(self._native)
