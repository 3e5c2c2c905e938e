"""The executor: the same results in the same order on every backend, caught errors kept in
place, and a scheduler that does not answer is a one-line error within the timeout."""

from __future__ import annotations

import socket
import time

import pytest
from typer.testing import CliRunner

from pipeline import executor
from pipeline.cli import app
from pipeline.executor import ExecutorError, map_jobs, open_executor

runner = CliRunner()


def square_or_fail(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x * x


@pytest.mark.parametrize("backend", ["inline", "processes", "dask"])
def test_results_in_job_order_with_errors_in_place(backend):
    done = []
    with open_executor(backend, 2) as ex:
        out = map_jobs(square_or_fail, list(range(6)), catch=(ValueError,), progress=done.append)
        assert ex.backend == backend
    assert [r for k, r in enumerate(out) if k != 3] == [0, 1, 4, 16, 25]
    assert isinstance(out[3], ValueError) and str(out[3]) == "three"
    assert sorted(done) == [str(k) for k in range(6)]
    assert executor.active() is None  # the block's executor ends with it


def test_an_uncaught_error_propagates():
    with open_executor("dask", 2), pytest.raises(ValueError, match="three"):
        map_jobs(square_or_fail, [1, 3])


def test_without_an_executor_jobs_decides():
    assert map_jobs(square_or_fail, [1, 2], jobs=2) == [1, 4]
    assert map_jobs(square_or_fail, [1, 2]) == [1, 4]


def test_unknown_backend_and_bad_address():
    with pytest.raises(ExecutorError, match="data.backend: expected one of inline"):
        with open_executor("threads", 2):
            pass
    with pytest.raises(ExecutorError, match="expected an address such as tcp://"):
        with open_executor("dask", 2, "localhost:8786"):
            pass


def test_a_scheduler_that_does_not_answer_is_an_error_within_the_timeout(monkeypatch):
    # A port that accepts connections and never speaks: the handshake waits for the timeout.
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(8)
    port = silent.getsockname()[1]
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 1.0)
    t0 = time.monotonic()
    try:
        with pytest.raises(ExecutorError, match=f"tcp://127.0.0.1:{port}: no Dask scheduler "
                                                f"answered within 1 s"):
            with open_executor("dask", 2, f"tcp://127.0.0.1:{port}"):
                pass
    finally:
        silent.close()
    assert time.monotonic() - t0 < 8


def test_the_scheduler_variable_is_read(monkeypatch, tmp_path):
    monkeypatch.setenv("RINGSIDE_SCHEDULER", "tcp://127.0.0.1:1")  # nothing listens on port 1
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 1.0)
    t0 = time.monotonic()
    result = runner.invoke(app, ["features", "--interim", str(tmp_path)])
    assert result.exit_code == 1
    assert "error: --scheduler tcp://127.0.0.1:1: no Dask scheduler answered" in result.output
    assert time.monotonic() - t0 < 5
