"""Sweep specifications: values by hand, units, samples, combinations, positioned errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sns_compiler.errors import SNSError
from sns_compiler.sweep.spec import combine, parse_param, parse_sample, value_text, variant_key


def test_grid_values_are_the_decimals_they_spell():
    """0.2799 + 2·5e-5 is 0.27999999999999997 in floating point; the grid gives 0.28 exactly (as a
    list would), and 0:1:lin11 gives 0.3 at index 3 (linspace: 0.30000000000000004)."""
    v = parse_param("a=0.2799:0.28025:step0.00005").values
    assert v == [0.2799, 0.27995, 0.28, 0.28005, 0.2801, 0.28015, 0.2802, 0.28025]
    assert parse_param("a=0:1:lin11").values[3] == 0.3
    assert parse_param("a=0:1:step0.3").values == [0.0, 0.3, 0.6, 0.9]
    assert parse_param("a=0.001:1000:log7").values[0] == 0.001


def test_list_lin_log_step_values():
    assert parse_param("a=1,2,5").values == [1.0, 2.0, 5.0]
    assert parse_param("a=0:1:lin5").values == [0.0, 0.25, 0.5, 0.75, 1.0]
    v = parse_param("a=0.01:1:log3").values
    assert v[0] == 0.01 and v[2] == 1.0 and math.isclose(v[1], 0.1, rel_tol=1e-15)
    assert parse_param("a=0:1:step0.25").values == [0.0, 0.25, 0.5, 0.75, 1.0]
    # the upper end is kept only when it falls on the grid
    assert parse_param("a=0:1:step0.3").values == pytest.approx([0.0, 0.3, 0.6, 0.9])
    assert parse_param("a=3:7:lin1").values == [3.0]


def test_units_are_canonical_and_inherited():
    a = parse_param("delta=0.01:1 mV:log3")
    assert a.unit == "mV" and a.values[0] == 0.01 and a.values[-1] == 1.0
    b = parse_param("tau=0.1 s,200 ms")
    assert b.unit == "ms" and b.values == [100.0, 200.0]
    c = parse_param("g=1:2 uS:step0.5")
    assert c.values == [1.0, 1.5, 2.0] and c.unit == "µS"
    assert parse_param("x=1,2").unit == ""
    assert value_text(0.1, "mV") == "0.1 mV" and value_text(2.0, "") == "2.0"


@pytest.mark.parametrize(
    ("item", "col", "text"),
    [
        ("delta", 1, "is not NAME=SPEC"),
        ("1x=1,2", 1, "is not a parameter name"),
        ("delta=", 7, "no values"),
        ("delta=0.1,zz", 11, "zz"),
        ("delta=0:1:lin", 11, "unknown range kind 'lin'"),
        ("delta=0:1:cubic4", 11, "unknown range kind 'cubic4'"),
        ("delta=0:1:log4", 7, "positive ends"),
        ("delta=1:0:step0.1", 9, "below the lower end"),
        ("delta=0:1:step-1", 15, "not positive"),
        ("delta=1 mV,2 ms", 12, "different dimensions"),
        ("delta=0:1:lin0", 14, "0 points"),
    ],
)
def test_bad_specs_point_at_their_column(item, col, text):
    with pytest.raises(SNSError) as exc:
        parse_param(item)
    d = exc.value.diagnostics[0]
    assert (d.loc.file, d.loc.line, d.loc.col) == ("--param", 1, col), str(exc.value)
    assert text in d.message


def test_grid_and_zip_order():
    a, b = parse_param("a=1,2"), parse_param("b=10,20,30")
    grid = combine([a, b], "grid")
    assert grid == [{"a": x, "b": y} for x in (1.0, 2.0) for y in (10.0, 20.0, 30.0)]
    c = parse_param("c=7,8")
    assert combine([a, c], "zip") == [{"a": 1.0, "c": 7.0}, {"a": 2.0, "c": 8.0}]
    with pytest.raises(SNSError, match="equal length"):
        combine([a, b], "zip")
    with pytest.raises(SNSError, match="swept twice"):
        combine([a, parse_param("a=3")], "grid")


def test_samples_are_seeded_and_within_bounds():
    lo_hi = parse_param("a=2:4")
    lg = parse_param("b=0.01:1:log")
    s1 = combine([lo_hi, lg], "grid", parse_sample("sobol:16"), seed=3)
    s2 = combine([lo_hi, lg], "grid", parse_sample("sobol:16"), seed=3)
    s3 = combine([lo_hi, lg], "grid", parse_sample("sobol:16"), seed=4)
    assert s1 == s2 and s1 != s3 and len(s1) == 16
    a = np.array([r["a"] for r in s1])
    b = np.array([r["b"] for r in s1])
    assert (a >= 2).all() and (a <= 4).all() and (b >= 0.01).all() and (b <= 1).all()
    # a scrambled Sobol sample of 16 points puts exactly one point in each 1/16 of every axis
    assert sorted(np.floor((a - 2) / 2 * 16).astype(int)) == list(range(16))
    assert sorted(np.floor(np.log(b / 0.01) / np.log(100) * 16).astype(int)) == list(range(16))
    r = combine([lo_hi], "grid", parse_sample("random:5"), seed=1)
    u = np.random.default_rng(1).random((5, 1))[:, 0]
    assert [x["a"] for x in r] == list(2 + u * 2)
    # a sampled block is one axis of the grid
    g = combine([parse_param("c=1,2"), lo_hi], "grid", parse_sample("random:3"), seed=0)
    assert len(g) == 6 and [x["c"] for x in g] == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]


def test_sample_errors():
    with pytest.raises(SNSError, match="bounds but no values"):
        combine([parse_param("a=0:1")], "grid")
    with pytest.raises(SNSError, match="no bounds"):
        combine([parse_param("a=0,1")], "grid", parse_sample("sobol:4"))
    with pytest.raises(SNSError, match="random:N or sobol:N"):
        parse_sample("halton:4")


def test_variant_key_is_exact():
    assert variant_key({"b": 0.1, "a": 1.0}) == variant_key({"a": 1.0, "b": 0.1})
    assert variant_key({"a": 0.1}) != variant_key({"a": 0.1 + 1e-17 * 2**4})
