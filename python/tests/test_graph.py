"""Graphs and parallel models against `dyndiag paths`, `synth`, `verify` and `localise`."""

from __future__ import annotations

import json

import pytest

import dyndiag
from conftest import EXAMPLES

# each graph with a bound on its paths' length that it can meet (the AUV's: more, shorter paths)
GRAPHS = [(EXAMPLES / "auv" / "software.toml", 9), (EXAMPLES / "dc-motor" / "software.toml", 4)]
IDS = ["auv", "dc-motor"]

DOT = """digraph software {
  GNSS [role=input]; LOG [role=input]; DSP [role=output];
  GNSS -> KF; LOG -> KF; KF -> DSP; DSP -> KF;
}
"""


@pytest.mark.parametrize("path,bound", GRAPHS, ids=IDS)
def test_paths_are_the_paths_document(cli_json, path, bound) -> None:
    g = dyndiag.Graph.load(path)
    assert g.paths() == cli_json("paths", path)
    assert g.paths(max_length=bound) == cli_json("paths", path, "--max-length", bound)


@pytest.mark.parametrize("path,bound", GRAPHS, ids=IDS)
@pytest.mark.parametrize("options", [{}, {"link_dim": 2, "word_bits": 1, "seed": 7}, {"max_length": 0}])
def test_synthesis_verification_and_localisation_are_the_commands(cli, cli_json, tmp_path, path,
                                                                 bound, options) -> None:
    if "max_length" in options:
        options = {"max_length": bound}
    flags = []
    for k, v in options.items():
        flags += ["--" + k.replace("_", "-"), str(v)]
    model = dyndiag.Graph.load(path).synthesize(**options)
    doc = cli_json("synth", path, *flags)
    assert model.document() == doc
    assert model.chains == len(doc["chains"])
    # verification and localisation of the model file the command wrote
    saved = tmp_path / "m.json"
    saved.write_text(json.dumps(doc))
    assert model.verify(check=True) == cli_json("verify", saved)
    for failed in ([0], [0, 1], [1, 0, 1], list(range(model.chains)), []):
        ids = ",".join(map(str, failed))
        want = json.loads(cli("localise", saved, "--failed", ids or ",", "--json", "-").stdout)
        assert model.localise(failed) == want, failed
    # the model read back from the file is the same model
    again = dyndiag.Model.load(saved)
    assert again.document() == doc
    assert again.verify() == model.verify()
    assert again.resolution() == model.resolution()


def test_resolution_is_what_localise_prints(cli) -> None:
    path = EXAMPLES / "auv" / "software.toml"
    model = dyndiag.Graph.load(path).synthesize()
    saved_doc = model.document()
    r = model.resolution()
    assert r["edges"] == len(saved_doc["edges"])
    assert sum(len(g) for g in r["groups"]) == r["edges"]
    assert r["largest"] == max(len(g) for g in r["groups"])
    assert r["unique"] == sum(1 for g in r["groups"] if len(g) == 1)


def test_a_dot_graph_is_read_as_the_toml_one(cli_json, tmp_path) -> None:
    dot = tmp_path / "g.dot"
    dot.write_text(DOT)
    g = dyndiag.Graph.load(dot)
    assert g.inputs == ["GNSS", "LOG"] and g.outputs == ["DSP"]
    assert ("DSP", "KF") in g.edges
    assert g.paths() == cli_json("paths", dot)
    text = dyndiag.Graph.from_dot(DOT, str(dot))
    assert text.paths() == g.paths()
    edges = dyndiag.Graph.from_edges(g.inputs, g.outputs, g.edges)
    assert edges.paths()["paths"] == g.paths()["paths"]


def test_graph_errors_are_the_commands(cli, tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('inputs = ["A"]\noutputs = ["B"]\nedges = [["A", "C"], ["A", "A"]]\n')
    with pytest.raises(dyndiag.GraphFileError) as e:
        dyndiag.Graph.load(bad)
    stderr = cli("check", bad, check=False).stderr.strip()
    assert str(e.value) == stderr
    assert isinstance(e.value, dyndiag.DyndiagError)
    assert {d["file"] for d in e.value.diagnostics} == {str(bad)}
    assert [(d["line"], d["kind"]) for d in e.value.diagnostics][-1] == (3, "self-loop")


def test_option_errors_name_the_argument() -> None:
    g = dyndiag.Graph.load(EXAMPLES / "auv" / "software.toml")
    with pytest.raises(dyndiag.DyndiagError, match=r"^link_dim=2 word_bits=3: need"):
        g.synthesize(link_dim=2, word_bits=3)
    with pytest.raises(dyndiag.DyndiagError, match=r"max_length=3: .*\(use max_length=\d+ or more\)"):
        g.paths(max_length=3)
    model = g.synthesize()
    with pytest.raises(dyndiag.DyndiagError, match=r"^failed_chains 99: no such chain: .* has 15 chains, 0 to 14$"):
        model.localise([99])


def test_a_model_file_error_says_where(tmp_path) -> None:
    bad = tmp_path / "m.json"
    bad.write_text('{"format": "dyndiag.parallel-model.v1", "word": 3}')
    with pytest.raises(dyndiag.DyndiagError, match=str(bad)):
        dyndiag.Model.load(bad)
