"""Shared fixtures: the repository's examples and the command line the package is compared with.

The tests compare the package with the `dyndiag` command (its CSV and JSON outputs, its error
messages): the binary is `target/release/dyndiag` of this repository (`cargo build --release -p
dyndiag`), or the one named by the DYNDIAG_BIN environment variable.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _binary() -> Path:
    given = os.environ.get("DYNDIAG_BIN")
    return Path(given) if given else ROOT / "target" / "release" / "dyndiag"


@pytest.fixture(scope="session")
def dyndiag_bin() -> Path:
    exe = _binary()
    if not exe.is_file():
        pytest.fail(f"{exe}: no dyndiag binary; build it with `cargo build --release -p dyndiag`")
    return exe


@pytest.fixture(scope="session")
def cli(dyndiag_bin: Path):
    """Run the command line: `cli("paths", FILE, "--json", "-")` → CompletedProcess (text)."""

    def run(*args: Any, check: bool = True) -> subprocess.CompletedProcess[str]:
        done = subprocess.run(
            [str(dyndiag_bin), "--quiet", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        if check and done.returncode != 0:
            raise AssertionError(f"dyndiag {' '.join(map(str, args))} failed:\n{done.stderr}")
        return done

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """The JSON a command writes to standard output with `--json -`."""

    def run(*args: Any) -> Any:
        return json.loads(cli(*args, "--json", "-").stdout)

    return run
