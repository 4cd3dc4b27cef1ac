"""The variant registry: name, label, plot style and structure in one place."""

from __future__ import annotations

import pytest

from hwbc_cli.control.variants import REGISTRY, VARIANTS, Variant, get_variant, legend_order
from hwbc_cli.errors import HwbcError


def test_every_variant_has_a_distinct_style_and_the_papers_legend_order():
    styles = {(v.color, v.linestyle) for v in REGISTRY.values()}
    assert len(styles) == len(REGISTRY) == 3
    assert [v.name for v in legend_order(VARIANTS)] == ["hro", "com_over_int", "int_over_com"]
    assert {v.name: v.projected for v in REGISTRY.values()} == {
        "int_over_com": True,
        "com_over_int": True,
        "hro": False,
    }


def test_a_variant_without_a_style_is_an_error():
    with pytest.raises(ValueError, match="needs a plot colour and line style"):
        Variant("new", "New", ("int", "com"), True, "", "-", 3)


def test_unknown_variant():
    with pytest.raises(HwbcError, match="unknown variant 'hr0'"):
        get_variant("hr0")
