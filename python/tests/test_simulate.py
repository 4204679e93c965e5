"""`Plant.simulate` against `dyndiag simulate --csv`: the same columns, value for value."""

from __future__ import annotations

import numpy as np
import pytest

import dyndiag
from compare import read_csv, same_number
from conftest import EXAMPLES

CASES = [
    # plant, seed, keyword arguments (and the same as flags)
    ("dc-motor/motor.toml", 7, {}),
    ("dc-motor/motor.toml", 3, {"fault": "tacho-stuck", "disturbance_scale": 0.5}),
    ("dc-motor/motor.toml", 11, {"fault": "none", "duration": 4.0}),
    ("dc-motor/motor2.toml", 5, {"fault_size": 0.5}),
    ("dc-motor/motor-discrete.toml", 2, {"bank": "speed-envelope"}),
    ("auv/gravimeter.toml", 1, {"duration": 20.0}),
]


def flags(kwargs: dict) -> list[str]:
    out = []
    for k, v in kwargs.items():
        out += ["--" + k.replace("_", "-"), str(v)]
    return out


def assert_frame_is_csv(frame, path) -> None:
    header, rows = read_csv(path)
    assert list(frame.columns) == header
    assert len(frame) == len(rows)
    for j, name in enumerate(header):
        col = frame[name].to_numpy()
        texts = [r[j] for r in rows]
        if col.dtype == bool:
            assert [("1" if v else "0") for v in col] == texts, name
        elif col.dtype == object:
            assert list(col) == texts, name
        else:
            bad = [k for k, (t, v) in enumerate(zip(texts, col)) if not same_number(t, float(v))]
            assert not bad, f"{name}: row {bad[0]}: CSV {texts[bad[0]]}, frame {col[bad[0]]!r}"


@pytest.mark.parametrize("plant,seed,kwargs", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_the_dataframe_is_the_csv_of_the_command_line(cli, tmp_path, plant, seed, kwargs) -> None:
    path = EXAMPLES / plant
    csv = tmp_path / "run.csv"
    cli("simulate", path, "--csv", csv, "--seed", seed, *flags(kwargs))
    frame = dyndiag.Plant.load(path).simulate(seed=seed, as_dataframe=True, **kwargs)
    assert_frame_is_csv(frame, csv)


def test_the_arrays_are_the_columns() -> None:
    p = dyndiag.Plant.load(EXAMPLES / "dc-motor" / "motor.toml")
    run = p.simulate(seed=4)
    assert isinstance(run, dyndiag.Simulation)
    k = len(run.t)
    assert k == 1201
    assert run.u.shape == (k, 1) and run.y.shape == (k, 1) and run.x.shape == (k, 2)
    np.testing.assert_array_equal(run.t, run.columns["t"])
    np.testing.assert_array_equal(run.y[:, 0], run.columns["y"])
    np.testing.assert_array_equal(run.x[:, 1], run.columns["x1"])
    assert run.hypotheses == ["nominal", "R", "tacho-bias", "tacho-stuck"]
    assert list(run.truth_names) == [run.hypotheses[i] for i in run.truth]
    assert run.fault == "R" and run.seed == 4
    # the counts of each bank are those of its decision instants
    for b in run.banks:
        wrong = sum(1 for (_, decided, truth) in b["instants"] if decided != truth)
        assert b["decisions"] == len(b["instants"])
        assert b["wrong"] == wrong
    assert run.columns["speed-envelope.nominal.consistent"].dtype == bool
    # the same seed, the same run
    again = p.simulate(seed=4)
    np.testing.assert_array_equal(again.y, run.y)
    assert not np.array_equal(p.simulate(seed=5).y, run.y)


def test_the_summary_is_the_command_lines(cli) -> None:
    path = EXAMPLES / "dc-motor" / "motor.toml"
    printed = cli("simulate", path, "--csv", "/dev/null", "--seed", 9).stdout
    run = dyndiag.Plant.load(path).simulate(seed=9)
    for b in run.banks:
        share = 100.0 * b["wrong"] / max(b["decisions"], 1)
        line = (
            f"bank {b['name']:<12} decisions {b['decisions']}, wrong {b['wrong']} ({share:.1f} %), "
            f"undetermined {b['undetermined']}"
        )
        assert line in printed, (line, printed)
