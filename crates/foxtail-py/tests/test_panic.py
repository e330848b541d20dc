"""A Rust panic never crosses into Python: it is raised as RuntimeError, whichever
wrapper the work ran in (the GIL released in place, the statics thread, the search's
thread pool)."""

import pytest

from foxtail import _native


@pytest.mark.parametrize("wrapper", ["detached", "statics", "pool"])
def test_a_rust_panic_becomes_runtime_error(wrapper):
    # _panic_for_tests is a hidden test-only entry point that panics inside the
    # wrapper named
    with pytest.raises(RuntimeError, match="internal error .*deliberate test panic") as e:
        _native._panic_for_tests(wrapper)
    # not a SolverError, and not pyo3's PanicException (a BaseException)
    assert type(e.value) is RuntimeError


def test_the_module_still_works_after_a_panic():
    with pytest.raises(RuntimeError):
        _native._panic_for_tests("pool")
    assert "mu_k" in _native.table1_json()
