"""The printing helpers of tetherlib.analysis.stable."""
import math

import pytest

from tetherlib.analysis import stable


@pytest.mark.parametrize("x, text", [(0.0, "0"), (5e-11, "< 1e-9"), (9e-11, "< 1e-9"), (-2e-13, "< 1e-12"),
                                     (3e-4, "< 1e-3"), (0.56, "< 1"), (0.67, "< 1"), (3.2, "3.2"),
                                     (None, "n/a"), (math.nan, "n/a")])
def test_bound(x, text):
    assert stable.bound(x) == text


def test_times_after_the_late_phase_begins_are_not_printed():
    assert stable.time_text(4923.14, 4892.4) == "chaotic"
    assert stable.time_text(3265.9, None) == "3265.9"
    assert stable.time_text(1445.6, 1570.2, "{:.0f}") == "1446"
    assert stable.time_text(None, 1.0) == "n/a"
    assert stable.time_text(1e4, math.nan) == "10000.0"  # NaN: never slack (a table's missing value)


def test_ladders():
    assert stable.under(1.58) == stable.under(1.69) == "under 2"
    assert stable.under(150.0) == "over 100"
    assert stable.at_least(0.85) == stable.at_least(0.83) == "80 % or more"
    assert stable.at_least(0.9) == "90 % or more"


def test_a_fixed_limit_gives_one_text_below_it():
    assert stable.bound(9e-11, 1e-8) == stable.bound(2e-10, 1e-8) == "< 1e-08"
    assert stable.bound(3e-7, 1e-8) == "3e-07"  # not below: the value itself, for the reader to see
