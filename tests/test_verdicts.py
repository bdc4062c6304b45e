"""Verdicts come out the other way when the numbers do."""

import math

from visgrasp_lite.verdicts import at_least, beyond_spread, higher, significant, to_markdown, within


def test_higher_flips_with_the_numbers_and_the_expectation():
    assert higher("c", "a", 80.0, "b", 70.0).holds is True
    assert higher("c", "a", 70.0, "b", 80.0).holds is False
    assert higher("c", "a", 70.0, "b", 80.0, expect=False).holds is True
    assert higher("c", "a", 80.0, "b", 79.5, margin=1.0).holds is False
    v = higher("c", "WOC", 81.25, "BOC", 60.0)
    assert "81.2 %" in v.text and "60.0 %" in v.text and "+21.2 points" in v.text and "as in the thesis" in v.text
    assert higher("c", "a", float("nan"), "b", 1.0).holds is None


def test_significance_and_spread():
    assert significant("c", 0.01, "F = 9", expect=True).holds is True
    assert significant("c", 0.2, "F = 1", expect=True).holds is False
    assert significant("c", 0.2, "F = 1", expect=False).holds is True
    assert significant("c", math.nan, "F = nan", expect=True).holds is None
    assert beyond_spread("c", 5.0, 2.0, "s.d.").holds is True
    assert beyond_spread("c", -1.0, 2.0, "s.d.").holds is False
    assert beyond_spread("c", 1.0, None, "s.d.").holds is None
    assert at_least("c", "a", 84.0, "b", 84.0).holds is True and at_least("c", "a", 83.9, "b", 84.0).holds is False


def test_markdown_tags_each_verdict():
    text = to_markdown([higher("x", "a", 2.0, "b", 1.0), higher("y", "a", 1.0, "b", 2.0)], "Title")
    assert text.splitlines()[0] == "**Title.**"
    assert "(agrees)" in text and "(disagrees)" in text and "**x**" in text


def test_within_flips_outside_its_range():
    assert within("c", "cost", 2.0, 0.0, 5.0).holds is True
    assert within("c", "cost", 20.7, 0.0, 5.0).holds is False and "above" in within("c", "cost", 20.7, 0, 5).text
    assert within("c", "cost", -1.0, 0.0, 5.0).holds is False
    assert within("c", "cost", float("nan"), 0.0, 5.0).holds is None


def test_spread_and_ranges_at_their_edges():
    """A difference beyond the spread either way decides it; a range includes its ends; a
    p-value equal to alpha is not significant; a margin must be exceeded, not met."""
    assert beyond_spread("c", -5.0, 2.0, "s.d.").holds is True and "-5.0 points" in beyond_spread("c", -5.0, 2.0, "s.d.").text
    assert beyond_spread("c", 2.0, 2.0, "s.d.").holds is False
    assert within("c", "cost", 0.0, 0.0, 5.0).holds is True and within("c", "cost", 5.0, 0.0, 5.0).holds is True
    assert significant("c", 0.05, "F = 4", expect=True).holds is False
    assert higher("c", "a", 81.0, "b", 80.0, margin=1.0).holds is False
    assert at_least("c", "a", 84.0, "b", 84.0).holds is True
