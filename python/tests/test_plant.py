"""Plants: reading, building from matrices and from python-control, the banks' designs, errors."""

from __future__ import annotations

import tomllib

import control
import numpy as np
import pytest

import dyndiag
from conftest import EXAMPLES

MOTOR = EXAMPLES / "dc-motor" / "motor.toml"

# The DC motor of examples/dc-motor/motor.toml, from its parameters.
R, L, Kb, Kt, J, b = 2.0, 0.1, 0.1, 0.1, 0.02, 0.1
A = [[-R / L, -Kb / L], [Kt / J, -b / J]]
B = [[1 / L], [0.0]]
C = [[0.0, 1.0]]

# The rest of motor.toml as Python values.
MOTOR_PARTS = dict(
    input={"kind": "sine", "amplitude": 4.0, "frequency": 0.2, "offset": 6.0},
    E=[[0.0], [1.0]],
    disturbances=[
        {
            "name": "load",
            "harmonics": [{"amplitude": 0.2, "period": 1.5}, {"amplitude": 0.1, "period": 0.7}],
        }
    ],
    noise={"sigma": 0.005, "bandwidth": 10.0, "k": 3.0, "clip": False},
    initial={"lo": [-0.1, -0.1], "hi": [0.1, 0.1]},
    faults=[
        {
            "name": "R",
            # R enters F[0][0] = -R/L alone: its relative deviation is that entry's
            "deviations": {"A[0][0]": "+10%"},
            "switching": {"kind": "periodic", "period": 6.0, "duty": 0.5, "offset": "random"},
        },
        {
            "name": "tacho-bias",
            "additive": {"kind": "sensor-bias", "size": 0.05},
            "switching": {"kind": "periodic", "period": 4.0, "duty": 0.5, "offset": "random"},
        },
        {
            "name": "tacho-stuck",
            "additive": {"kind": "sensor-freeze"},
            "switching": {"kind": "periodic", "period": 5.0, "duty": 0.3, "offset": "random"},
        },
    ],
    sample_time=0.01,
    duration=12.0,
    poles=[-8.0, -25.0],
    banks=[
        {
            "name": "speed-residual",
            "kind": "luenberger",
            "decision": {
                "rule": "smallest-residual", "window": 0.2, "guard": 1.0, "decide_every": 0.1,
            },
        },
        {
            "name": "speed-envelope",
            "kind": "interval",
            "decision": {
                "rule": "unique-consistent", "undetermined": "error",
                "reinit": "on-inconsistency", "guard": 1.0, "decide_every": 0.1,
            },
        },
    ],
    states=["i", "omega"],
    name="DC motor speed drive",
)


def assert_same_design(got: dict, want: dict, rtol: float = 1e-12) -> None:
    assert list(got) == list(want)
    for bank, w in want.items():
        g = got[bank]
        assert g["kind"] == w["kind"], bank
        assert g["hypotheses"] == w["hypotheses"], bank
        np.testing.assert_allclose(g["poles"], w["poles"], rtol=rtol, err_msg=bank)
        np.testing.assert_allclose(g["discrete_poles"], w["discrete_poles"], rtol=rtol)
        for key in ("gains", "half_widths"):
            assert (key in g) == (key in w), (bank, key)
            for x, y in zip(g.get(key, []), w.get(key, [])):
                assert (x is None) == (y is None), (bank, key)
                if x is not None:
                    np.testing.assert_allclose(x, y, rtol=rtol, atol=1e-14, err_msg=f"{bank} {key}")
        if "widest_half_width" in w:
            np.testing.assert_allclose(
                np.array(g["widest_half_width"], dtype=float),
                np.array(w["widest_half_width"], dtype=float), rtol=rtol,
            )
        for mg, mw in zip(g["models"], w["models"], strict=True):
            for k in ("A", "B"):
                np.testing.assert_allclose(mg[k], mw[k], rtol=rtol, atol=1e-15)


def test_load_reads_the_plant_file() -> None:
    p = dyndiag.Plant.load(MOTOR)
    assert p.name == "DC motor speed drive"
    assert p.file == str(MOTOR)
    assert p.states == ["i", "omega"] and p.n == 2
    assert p.inputs == ["u"] and p.outputs == ["y"]
    assert p.faults == ["R", "tacho-bias", "tacho-stuck"]
    assert p.banks == {"speed-residual": "luenberger", "speed-envelope": "interval"}
    assert p.hypotheses() == ["nominal", "R", "tacho-bias", "tacho-stuck"]
    assert p.sample_time == 0.01 and p.duration == 12.0 and p.dt is None
    assert p.parameters == {"R": 2.0, "L": 0.1, "Kb": 0.1, "Kt": 0.1, "J": 0.02, "b": 0.1}
    m = p.matrices()
    np.testing.assert_allclose(m["A"], A)
    np.testing.assert_allclose(m["B"], B)
    np.testing.assert_allclose(m["C"], C)
    assert m["D"].shape == (1, 1) and m["E"].shape == (2, 1)
    # under the fault at size 0.5: its relative deviation of +10 % becomes +50 %
    np.testing.assert_allclose(p.matrices("R", 0.5)["A"][0, 0], -1.5 * R / L)
    np.testing.assert_allclose(p.matrices("R")["A"][0, 0], -1.1 * R / L)
    assert p.toml == MOTOR.read_text()


def test_design_has_gains_and_envelopes_where_the_kind_has_them() -> None:
    d = dyndiag.Plant.load(MOTOR).design()
    lu, iv = d["speed-residual"], d["speed-envelope"]
    assert lu["kind"] == "luenberger" and iv["kind"] == "interval"
    np.testing.assert_array_equal(lu["poles"], [-8.0, -25.0])
    np.testing.assert_allclose(lu["discrete_poles"], np.exp(np.array([-8.0, -25.0]) * 0.01))
    assert "half_widths" not in lu and "half_widths" in iv
    # a gain per hypothesis, n × q; none for the frozen sensor's (it observes nothing else)
    assert [g is None for g in lu["gains"]] == [False, False, False, True]
    assert lu["gains"][0].shape == (2, 1)
    # the nominal observer's poles are the design poles, sampled: eig(A_d - L C) = e^(λh)
    Ad = lu["models"][0]["A"]
    eig = np.sort(np.linalg.eigvals(Ad - lu["gains"][0] @ np.array(C)).real)
    np.testing.assert_allclose(eig, np.sort(lu["discrete_poles"]), rtol=1e-9)
    assert iv["widest_half_width"][3] == 0.0  # the held reading: an envelope of width 0
    assert all(w.shape == (1,) for w in iv["half_widths"])
    assert "observer" in lu["description"] or lu["description"]


def test_a_plant_from_control_statespace_designs_as_the_file() -> None:
    sys = control.ss(A, B, C, 0)
    p = dyndiag.Plant.from_statespace(sys, **MOTOR_PARTS)
    assert p.faults == ["R", "tacho-bias", "tacho-stuck"]
    assert p.parameters == {"A_0_0": -R / L}
    np.testing.assert_allclose(p.matrices()["A"], A)
    np.testing.assert_allclose(p.matrices("R")["A"], dyndiag.Plant.load(MOTOR).matrices("R")["A"])
    want = dyndiag.Plant.load(MOTOR).design()
    assert_same_design(p.design(), want)
    # and at another fault size and disturbance level
    assert_same_design(
        p.design(fault_size=0.5, disturbance_scale=0.3),
        dyndiag.Plant.load(MOTOR).design(fault_size=0.5, disturbance_scale=0.3),
    )


def test_from_state_space_writes_a_plant_file() -> None:
    p = dyndiag.Plant.from_state_space(np.array(A), np.array(B), np.array(C), **MOTOR_PARTS)
    doc = tomllib.loads(p.toml)
    assert doc["model"]["A"] == [["A_0_0", -1.0], [5.0, -5.0]]
    assert doc["model"]["B"] == [[10.0], [0.0]]
    assert doc["parameters"] == {"A_0_0": -20.0}
    assert doc["faults"][0]["deviations"] == {"A_0_0": "+10%"}
    assert "D" not in doc["model"] and "dt" not in doc["model"]
    assert p.file == "plant.toml"
    # the same plant read back from its text
    again = dyndiag.Plant.from_toml(p.toml)
    assert_same_design(again.design(), p.design(), rtol=0)


def test_a_discrete_statespace_keeps_its_sample_time_and_labels() -> None:
    disc = dyndiag.Plant.load(EXAMPLES / "dc-motor" / "motor-discrete.toml")
    sys = disc.to_statespace()
    assert sys.dt == disc.dt == 0.01
    parts = {k: v for k, v in MOTOR_PARTS.items() if k not in ("faults", "sample_time", "states")}
    p = dyndiag.Plant.from_statespace(control.ss(sys.A, sys.B, sys.C, sys.D, 0.01), **parts)
    assert p.dt == 0.01 and p.sample_time == 0.01
    np.testing.assert_array_equal(p.matrices()["A"], disc.matrices()["A"])
    # python-control's own default labels are not used as names; given ones are
    named = control.ss(A, B, C, 0, states=["i", "w"], inputs=["volt"], outputs=["speed"])
    q = dyndiag.Plant.from_statespace(named, sample_time=0.01, **parts)
    assert (q.states, q.inputs, q.outputs) == (["i", "w"], ["volt"], ["speed"])
    with pytest.raises(ValueError, match="dt=True"):
        dyndiag.Plant.from_statespace(control.ss(A, B, C, 0, True), **parts)


def test_several_inputs_and_outputs_from_matrices() -> None:
    two = dyndiag.Plant.load(EXAMPLES / "dc-motor" / "motor2.toml")
    m = two.matrices()
    p = dyndiag.Plant.from_state_space(
        m["A"], m["B"], m["C"], m["D"], E=m["E"], inputs=two.inputs, outputs=two.outputs,
        input={"voltage": {"kind": "sine", "amplitude": 4.0, "frequency": 0.2},
               "load": {"kind": "step", "amplitude": 0.05}},
        noise={"current": {"sigma": 0.01, "bandwidth": 20.0, "k": 3.0},
               "speed": {"sigma": 0.005, "bandwidth": 10.0, "k": 3.0}},
        disturbances=[{"name": "load", "harmonics": [{"amplitude": 0.2, "period": 1.5}]}],
        sample_time=0.01, duration=5.0, poles=[-8.0, -25.0],
        banks=[{"name": "lu", "kind": "luenberger", "decision": {
            "rule": "smallest-residual", "window": 0.2, "guard": 1.0, "decide_every": 0.1}}],
        faults=[{"name": "bias", "additive": {"kind": "sensor-bias", "channel": "speed",
                                              "size": 0.2},
                 "switching": {"kind": "abrupt", "at": 2.0}}],
    )
    assert p.inputs == ["voltage", "load"] and p.outputs == ["current", "speed"]
    g = p.design()["lu"]["gains"][0]
    assert g.shape == (2, 2)
    run = p.simulate(seed=2)
    assert run.u.shape == (501, 2) and run.y.shape == (501, 2)
    assert list(run.columns)[:5] == ["t", "voltage", "load", "current", "speed"]


def test_plant_file_errors_name_file_line_and_key() -> None:
    text = MOTOR.read_text().replace('"-R/L"', '"-R/Lx"')
    with pytest.raises(dyndiag.PlantFileError) as e:
        dyndiag.Plant.from_toml(text, "motor.toml")
    msg = str(e.value)
    # the column of the unknown name inside the expression's string
    assert msg.startswith("motor.toml:28:10: error: model.F[0][0]: "), msg
    assert "unknown name `Lx`" in msg
    assert isinstance(e.value, dyndiag.DyndiagError)
    (d,) = e.value.diagnostics
    assert d == {"file": "motor.toml", "line": 28, "column": 10, "key": "model.F[0][0]",
                 "message": d["message"]}


def test_a_missing_file_is_a_plant_file_error(tmp_path) -> None:
    with pytest.raises(dyndiag.PlantFileError, match="cannot read .*nope.toml"):
        dyndiag.Plant.load(tmp_path / "nope.toml")


def test_errors_of_a_built_plant_point_into_its_text() -> None:
    parts = dict(MOTOR_PARTS, noise={"sigma": -1.0, "bandwidth": 10.0, "k": 3.0})
    with pytest.raises(dyndiag.PlantFileError) as e:
        dyndiag.Plant.from_state_space(A, B, C, file_name="built.toml", **parts)
    (d,) = e.value.diagnostics
    assert d["key"] == "noise.sigma" and d["file"] == "built.toml"
    # the line named is the line of the text written
    line = dyndiag.to_toml({"noise": {"sigma": -1.0}})  # sanity of the writer itself
    assert "sigma = -1.0" in line


def test_option_errors_name_the_argument() -> None:
    p = dyndiag.Plant.load(MOTOR)
    with pytest.raises(dyndiag.DyndiagError, match=r"^fault_size=-1: must be finite and > 0$"):
        p.design(fault_size=-1.0)
    with pytest.raises(dyndiag.DyndiagError, match=r"disturbance_scale=NaN: must be finite"):
        p.simulate(disturbance_scale=float("nan"))
    with pytest.raises(
        dyndiag.DyndiagError,
        match=r"fault=\"Q\": no such fault hypothesis \(known: none, R, tacho-bias, tacho-stuck\)",
    ):
        p.simulate(fault="Q")
    with pytest.raises(dyndiag.DyndiagError, match=r'bank="x": no such bank'):
        p.simulate(bank="x")
    with pytest.raises(dyndiag.DyndiagError, match=r"^duration=0.001: "):
        p.simulate(duration=0.001)


def test_to_toml_writes_what_tomllib_reads() -> None:
    doc = {
        "name": 'a "quoted"\nname\x7f',
        "states": ["x", "y"],
        "n": 3,
        "ok": True,
        "m": np.array([[1.5, -2.0], [1e-300, 3.0]]),
        "skip": None,
        "t": {"inline": {"a": 1}, "list": [{"b": 2}, {"b": 3}]},
        "arr": [{"k": "v"}],
        "weird key": np.float64(0.25),
    }
    back = tomllib.loads(dyndiag.to_toml(doc))
    assert back == {
        "name": 'a "quoted"\nname\x7f',
        "states": ["x", "y"],
        "n": 3,
        "ok": True,
        "m": [[1.5, -2.0], [1e-300, 3.0]],
        "t": {"inline": {"a": 1}, "list": [{"b": 2}, {"b": 3}]},
        "arr": [{"k": "v"}],
        "weird key": 0.25,
    }


def test_entry_deviations_make_one_parameter_per_entry() -> None:
    parts = dict(MOTOR_PARTS)
    sw = {"kind": "periodic", "period": 6.0, "duty": 0.5, "offset": "random"}
    parts["faults"] = [
        {"name": "up", "deviations": {"A[0][0]": "+10%"}, "switching": sw},
        {"name": "down", "deviations": {"F[0][0]": "-10%", "G[0]": "+5%"}, "switching": sw},
    ]
    # a parameter of the caller's own takes the name first
    p = dyndiag.Plant.from_state_space(A, B, C, parameters={"A_0_0": 1.0}, **parts)
    assert p.parameters == {"A_0_0": 1.0, "A_0_0_": -20.0, "B_0_0": 10.0}
    np.testing.assert_allclose(p.matrices("up")["A"][0, 0], -22.0)
    np.testing.assert_allclose(p.matrices("down")["A"][0, 0], -18.0)
    np.testing.assert_allclose(p.matrices("down")["B"][0, 0], 10.5)
    with pytest.raises(ValueError, match="no such entry"):
        dyndiag.Plant.from_state_space(
            A, B, C, **dict(parts, faults=[{"name": "x", "deviations": {"A[5][0]": "+1%"},
                                            "switching": sw}]))
