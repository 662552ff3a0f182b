"""The shared Dask cluster (parallel/cluster.py): tasks in order, a failure re-raised."""

import operator

import pytest

from parallel.cluster import map_ordered, start_client


def _fail(x):
    raise ArithmeticError(f"task {x} failed")


def test_tasks_come_back_in_the_order_of_their_arguments(dask_scheduler):
    client, cluster = start_client(1, dask_scheduler)
    assert cluster is None
    try:
        seen = []
        args = [(k, 10 - k) for k in range(8)]
        out = map_ordered(client, operator.sub, args, done=seen.append)
        assert out == [a - b for a, b in args] and seen == [1] * 8
        with pytest.raises(ArithmeticError, match="task 3 failed"):
            map_ordered(client, _fail, [(3,)])
    finally:
        client.close()


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="workers must be >= 1"):
        start_client(0)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        start_client(1, "tcp://127.0.0.1:9")
