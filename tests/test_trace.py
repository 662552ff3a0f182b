"""Tests of twin.trace: rows are kept in order, growth loses nothing, names are checked."""

import numpy as np
import pytest

from twin.trace import Trace, qpos_names, qpos_of


def test_append_and_grow_keep_every_row():
    tr = Trace(["a", "b"], capacity=2)
    for k in range(1000):
        tr.append(0.001 * k, (k, -2.0 * k))
    assert len(tr) == 1000
    np.testing.assert_allclose(tr.times, 0.001 * np.arange(1000), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(tr.column("a"), np.arange(1000.0))
    np.testing.assert_array_equal(tr.column("b"), -2.0 * np.arange(1000.0))
    d = tr.as_dict()
    assert set(d) == {"time", "a", "b"}
    d["a"][0] = 99.0  # a copy: the trace is unchanged
    assert tr.column("a")[0] == 0.0


def test_bad_names_and_columns():
    with pytest.raises(ValueError, match="unique"):
        Trace(["a", "a"])
    with pytest.raises(ValueError, match="capacity"):
        Trace(["a"], capacity=0)
    with pytest.raises(KeyError, match="no trace column 'c'"):
        Trace(["a"]).column("c")


def test_qpos_columns_round_trip():
    class M:
        nq = 3

    names = qpos_names(M)
    assert names == ["qpos[0]", "qpos[1]", "qpos[2]"]
    tr = Trace(["x", *names])
    tr.append(0.0, [1.0, 0.1, 0.2, 0.3])
    tr.append(0.5, [2.0, 0.4, 0.5, 0.6])
    np.testing.assert_array_equal(qpos_of(tr, 3), [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])


def test_rows_copies_a_slice_that_later_appends_do_not_touch():
    tr = Trace(["a", "b"], capacity=2)
    for i in range(5):
        tr.append(0.1 * i, [i, 10 * i])
    part = tr.rows(1, 4)
    np.testing.assert_allclose(part.times, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(part.column("b"), [10, 20, 30])
    tr.append(0.5, [5, 50])
    part.append(9.0, [0, 0])  # a copy: grows on its own
    assert len(tr) == 6 and len(part) == 4
    assert len(tr.rows(4)) == 2 and len(tr.rows(7, 9)) == 0


def test_arm_motion_keeps_the_qpos_rows_of_a_span_on_its_own_clock():
    from twin.trace import ArmMotion

    tr = Trace(["qpos[0]", "qpos[1]", "pot_v"], capacity=4)
    for k in range(10):
        tr.append(1.0 + 0.1 * k, (k, -k, 9.0))
    m = ArmMotion.from_trace(tr, start_s=1.2, stop_s=1.5)
    np.testing.assert_allclose(m.times_s, [0.0, 0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_array_equal(m.qpos, [[2, -2], [3, -3], [4, -4], [5, -5]])
