"""The private helpers shared across packages (`lietorch_cartan._internal`)."""

from fractions import Fraction as F

from lietorch_cartan._internal.series import bernoulli


def test_bernoulli_numbers():
    assert [bernoulli(k) for k in range(7)] == [1, F(-1, 2), F(1, 6), 0, F(-1, 30), 0, F(1, 42)]
