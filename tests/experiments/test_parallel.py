"""The task runner behind sweep and compare: every executor gives every result once."""

import pytest

from gaitsynth.errors import ConfigError
from gaitsynth.experiments.parallel import executor_of, run_tasks


def square_plus(x: int, y: int) -> int:
    return x * x + y


@pytest.mark.parametrize(
    "executor", ["serial", "processes", pytest.param("local-cluster", marks=pytest.mark.slow)]
)
def test_each_executor_returns_every_result_once(executor):
    if executor == "local-cluster":
        pytest.importorskip("dask.distributed")
    tasks = [(i, 10 * i) for i in range(5)]
    got: dict = {}
    run_tasks(square_plus, tasks, lambda t, r: got.setdefault(t, r), executor=executor,
              workers=2)  # fmt: skip
    assert got == {t: t[0] ** 2 + t[1] for t in tasks}


@pytest.mark.parametrize(
    "args, expected",
    [((1, None, None), ("serial", 1)), ((3, None, None), ("processes", 3)),
     ((1, 4, None), ("local-cluster", 4)), ((2, None, "tcp://h:8786"), ("dask", 2))],
)  # fmt: skip
def test_cli_options_map_to_an_executor(args, expected):
    assert executor_of(*args) == expected


@pytest.mark.parametrize("args", [(0, None, None), (1, 0, None), (1, 2, "tcp://h:8786")])
def test_bad_executor_options_are_refused(args):
    with pytest.raises(ConfigError):
        executor_of(*args)


def test_an_unknown_executor_is_refused():
    with pytest.raises(ConfigError, match="unknown executor"):
        run_tasks(square_plus, [(1, 2)], lambda t, r: None, executor="threads")
