"""pytest.approx has no absolute floor in this suite (tests/conftest.py sets its default abs to 0).

With pytest's default abs=1e-12, every comparison below would pass: tiny numbers (cumulants of Delta T/T
maps are 1e-14 ... 1e-25) would agree with anything of magnitude below 1e-12.
"""

from decimal import Decimal

import numpy as np
import pytest


def test_scalar_has_no_absolute_floor():
    assert 2e-14 != pytest.approx(1e-14, rel=0.01)
    assert 1e-14 != pytest.approx(3e-14)
    assert 0.0 != pytest.approx(1e-20)
    assert 1e-20 != pytest.approx(0.0)
    assert -1e-13 != pytest.approx(1e-13, rel=0.5)
    assert 1.01e-14 == pytest.approx(1e-14, rel=0.02)  # the relative tolerance still works


def test_containers_have_no_absolute_floor():
    assert np.array([1e-14, 2e-14]) != pytest.approx(np.array([1e-14, 4e-14]), rel=0.01)
    assert [1e-14, 2e-14] != pytest.approx([1e-14, 4e-14], rel=0.01)
    assert {"k4": 2e-19} != pytest.approx({"k4": 1e-19}, rel=0.01)
    assert Decimal("2e-14") != pytest.approx(Decimal("1e-14"), rel=Decimal("0.01"))


def test_explicit_abs_still_applies():
    assert 1e-20 == pytest.approx(0.0, abs=1e-18)
    assert 1e-20 != pytest.approx(0.0, abs=1e-21)


def test_nan_is_not_approximately_anything():
    assert float("nan") != pytest.approx(1e-14)
    assert float("nan") != pytest.approx(0.0, abs=1.0)
