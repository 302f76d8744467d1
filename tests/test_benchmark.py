"""The timing harness every experiment uses (`lietorch_cartan.benchmark`)."""

import jax.numpy as jnp
import numpy as np

from lietorch_cartan import benchmark


def test_measure_alternates_and_reports_failures(capsys):
    order = []

    def call(name):
        def f():
            order.append(name)
            return jnp.ones(3)
        return f

    def broken():
        raise MemoryError("out of device memory")

    res = benchmark.measure({"a": call("a"), "b": call("b"), "oom": broken}, rounds=3,
                            min_seconds=0.0, depth=2)
    assert set(res) == {"a", "b"}  # the failing implementation is left out, not fatal
    assert "oom failed: MemoryError" in capsys.readouterr().out
    first, times = res["a"]
    assert first > 0 and len(times) == 3 and all(t > 0 for t in times)
    # one first call each, then per round depth calls of a, then of b: alternating rounds
    assert order == ["a", "b"] + (["a"] * 2 + ["b"] * 2) * 3


def test_bind_and_union_length_and_machine():
    call = benchmark.bind(lambda x, y: x * y, [np.arange(3.0), np.full(3, 2.0)])
    np.testing.assert_array_equal(call(), [0.0, 2.0, 4.0])
    assert benchmark.union_length([(0, 2), (1, 3), (5, 6), (5.5, 5.7)]) == 4.0
    assert benchmark.union_length([]) == 0.0
    assert np.isnan(benchmark.device_busy([], 4)[0])  # no trace: NaN, not 0
    info = benchmark.machine()
    assert {"cpu", "cores", "jax", "device", "loadavg_start"} <= set(info)
