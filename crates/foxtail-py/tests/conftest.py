"""Shared fixtures: the repository root as the working directory (configs/ paths
are relative to it, as for the CLI) and the built CLI binary to compare against."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
DATA = pathlib.Path(__file__).resolve().parent / "data"


@pytest.fixture(autouse=True)
def repo_cwd(monkeypatch):
    monkeypatch.chdir(REPO)


def cli_path():
    """The CLI binary: $FOXTAIL_BIN, else target/ci/foxtail (what `cargo test
    --workspace --profile ci` builds), else target/release/foxtail."""
    env = os.environ.get("FOXTAIL_BIN")
    if env:
        return pathlib.Path(env)
    for profile in ("ci", "release"):
        p = REPO / "target" / profile / "foxtail"
        if p.exists():
            return p
    pytest.skip("no foxtail binary: build it with cargo build --profile ci, or set FOXTAIL_BIN")


def run_cli(*args, check=True):
    out = subprocess.run(
        [str(cli_path()), *map(str, args)], cwd=REPO, capture_output=True, text=True
    )
    if check and out.returncode != 0:
        raise AssertionError(f"foxtail {' '.join(map(str, args))}: exit {out.returncode}: {out.stderr}")
    return out


def cli_json(*args):
    return json.loads(run_cli(*args).stdout)


def plain(value):
    """numpy arrays back to lists, for comparing with the CLI's JSON."""
    import numpy as np

    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def without(value, keys):
    """`value` with every entry named in `keys` dropped, at any depth (wall times)."""
    if isinstance(value, dict):
        return {k: without(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [without(v, keys) for v in value]
    return value
