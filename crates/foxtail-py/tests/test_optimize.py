"""optimize and evaluate give the CLI's numbers (recommended.json, `evaluate --json`),
bad configs raise ValueError naming the field, and Ctrl-C stops a search within a
second."""

import json
import os
import signal
import threading
import time

import pytest

import foxtail
from conftest import DATA, run_cli, without

TINY = DATA / "optimize-tiny.json"
WALL = {"wall_time_s"}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt")
    py = foxtail.optimize(TINY, out=out / "py")
    run_cli("optimize", TINY, "--out", out / "cli")
    return py, out


def test_optimize_matches_cli(tiny_run):
    py, out = tiny_run
    cli = json.loads((out / "cli" / "recommended.json").read_text())
    written = json.loads((out / "py" / "recommended.json").read_text())
    # the description names the config as given, which is the same path here
    assert without(py["recommended"], WALL) == without(cli, WALL)
    assert written == py["recommended"]
    rep = py["report"]
    assert rep["evaluation"]["objective"] == cli["design"]["objective"]
    assert [h["stage"] for h in rep["search"]["history"]][:2] == [
        "baseline:uniform",
        "baseline:paper_graded",
    ]


def test_evaluate_matches_cli(tiny_run, tmp_path):
    py, out = tiny_run
    rec = out / "cli" / "recommended.json"
    cli = json.loads(run_cli("evaluate", rec, "--json").stdout)
    by_path = foxtail.evaluate(rec)
    assert without(by_path, WALL) == without(cli, WALL)
    assert by_path["objective"] == py["report"]["evaluation"]["objective"]
    design = {"config": str(TINY), "parameters": py["report"]["parameters"]}
    f = tmp_path / "design.json"
    f.write_text(json.dumps(design))
    cli2 = json.loads(run_cli("evaluate", f, "--json").stdout)
    assert without(foxtail.evaluate(design), WALL) == without(cli2, WALL)


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"search.population": 0}, "search.population"),
        ({"objective.cycles": 1}, "objective.cycles"),
        ({"search.no_such": 1}, "no_such"),
    ],
)
def test_bad_config_raises_value_error_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        foxtail.optimize(TINY, **overrides)


def test_bad_design_raises_value_error():
    with pytest.raises(ValueError, match="parameters"):
        foxtail.evaluate({"config": str(TINY), "parameters": [1.0]})


def test_ctrl_c_stops_an_optimisation_within_a_second():
    timer = threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        foxtail.optimize("configs/optimize/default.json")
    stopped = time.perf_counter() - start
    timer.join()
    assert stopped < 2.5, f"stopped {stopped - 1.5:.2f} s after Ctrl-C"
