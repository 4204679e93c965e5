"""`Plant.evaluate` against `dyndiag evaluate`: the same results.json but for the timing."""

from __future__ import annotations

import json
import threading

import pandas as pd
import pytest

import dyndiag
from conftest import EXAMPLES

MOTOR = EXAMPLES / "dc-motor" / "motor.toml"

CASES = [
    # plant, keyword arguments
    ("dc-motor/motor.toml", dict(runs=12, seed=5, fault_sizes=[0.5, 1.0], disturbance_scales=[0.5, 1.0],
                                 fault_free_runs=6, tuning_runs=3)),
    # several inputs and outputs, a Kalman bank
    ("dc-motor/motor2.toml", dict(runs=4, seed=2, fault_sizes=[1.0], disturbance_scales=[1.0],
                                  fault_free_runs=2, tuning_runs=2, threads=1)),
    # the same with its Kalman bank's setting written "tune": chosen on tuning runs
    ("dc-motor/motor2.toml:tune", dict(runs=3, seed=4, fault_sizes=[0.5], disturbance_scales=[0.5],
                                       fault_free_runs=2, tuning_runs=2)),
]


def flags(kwargs: dict) -> list[str]:
    out = []
    for k, v in kwargs.items():
        value = ",".join(map(str, v)) if isinstance(v, list) else str(v)
        out += ["--" + k.replace("_", "-"), value]
    return out


def without_timing(results: dict) -> dict:
    return {k: v for k, v in results.items() if k != "timing"}


@pytest.mark.parametrize("plant,kwargs", CASES, ids=[c[0] for c in CASES])
def test_the_results_are_results_json(cli, tmp_path, plant, kwargs) -> None:
    plant, _, variant = plant.partition(":")
    path = EXAMPLES / plant
    if variant == "tune":
        text = path.read_text()
        assert "switch_probability = 1e-3" in text
        # a copy elsewhere: motor2.toml reads no other file
        path = tmp_path / path.name
        path.write_text(text.replace("switch_probability = 1e-3", 'switch_probability = "tune"'))
    cli("evaluate", path, "--out", tmp_path / "eval", *flags(kwargs))
    want = json.loads((tmp_path / "eval" / "results.json").read_text())
    got = dyndiag.Plant.load(path).evaluate_results(**kwargs)
    assert without_timing(got) == without_timing(want)
    assert set(got["timing"]) == set(want["timing"])
    assert got["timing"]["tuning_runs"] == want["timing"]["tuning_runs"]
    if variant == "tune":
        assert any(c["tuned"] is not None for c in got["cells"])


def test_the_dataframe_has_a_row_per_cell_with_the_cells_fields() -> None:
    p = dyndiag.Plant.load(MOTOR)
    kwargs = dict(runs=6, seed=1, fault_sizes=[1.0], disturbance_scales=[0.5, 1.0],
                  fault_free_runs=3, tuning_runs=0)
    results = p.evaluate_results(**kwargs)
    frame = p.evaluate(**kwargs)
    assert isinstance(frame, pd.DataFrame)
    assert len(frame) == len(results["cells"]) == 2 * 2  # two banks, two cells
    for (_, row), cell in zip(frame.iterrows(), results["cells"]):
        for k, v in cell.items():
            if isinstance(v, dict):
                for kk, vv in v.items():
                    assert row[f"{k}.{kk}"] == vv, (k, kk)
            else:
                assert row[k] == v, k
    assert frame.attrs["seed"] == 1 and frame.attrs["protocol"] == results["protocol"]
    cells = p.evaluate(**kwargs, as_dataframe=False)
    assert cells == results["cells"]


def test_progress_is_called_up_to_the_total_and_threads_do_not_change_results() -> None:
    p = dyndiag.Plant.load(MOTOR)
    seen: list[tuple[int, int]] = []
    lock = threading.Lock()

    def progress(done: int, total: int) -> None:
        with lock:
            seen.append((done, total))

    kwargs = dict(runs=8, seed=3, fault_sizes=[0.5], disturbance_scales=[1.0], fault_free_runs=4,
                  tuning_runs=0)
    one = p.evaluate_results(threads=1, progress=progress, **kwargs)
    two = p.evaluate_results(threads=2, **kwargs)
    assert without_timing(one) == without_timing(two)
    assert seen and seen[-1][0] == seen[-1][1]
    assert one["timing"]["threads"] == 1


def test_an_exception_of_progress_is_raised() -> None:
    def progress(done: int, total: int) -> None:
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        dyndiag.Plant.load(MOTOR).evaluate_results(runs=2, fault_sizes=[1.0], disturbance_scales=[1.0],
                                                   fault_free_runs=1, tuning_runs=0, progress=progress)


def test_bad_options_are_named_as_arguments(cli, tmp_path) -> None:
    p = dyndiag.Plant.load(MOTOR)
    with pytest.raises(dyndiag.DyndiagError) as e:
        p.evaluate(runs=0)
    assert str(e.value).startswith("runs=0: ")
    flag = cli("evaluate", MOTOR, "--out", tmp_path / "o", "--runs", 0, check=False).stderr.strip()
    # the same message, the flag spelled as an argument
    assert str(e.value) == flag.replace("--runs 0", "runs=0")
    with pytest.raises(dyndiag.DyndiagError, match=r"^fault_sizes="):
        p.evaluate(fault_sizes=[-0.5])
    with pytest.raises(dyndiag.DyndiagError, match=r"^disturbance_scales="):
        p.evaluate(disturbance_scales=[])
