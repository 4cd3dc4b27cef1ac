"""The controller variants of the paper (Table I, eq. 20/21): one registry for name, legend label,
plot style and structure. A variant is data, not a copy of the controller (hierarchy.py reads it).
"""

from __future__ import annotations

from dataclasses import dataclass

from hwbc_cli.errors import HwbcError


@dataclass(frozen=True)
class Variant:
    name: str
    label: str  # the paper's legend name
    order: tuple[str, str]  # tasks on levels 2 and 3
    projected: bool  # True: eq. (3) projectors; False: HRO (eq. 20/21)
    color: str  # plot style (matplotlib colour, line style, marker); every variant must have one
    linestyle: str
    legend_rank: int  # position in the paper's legends (figures draw in this order)
    marker: str = "o"

    def __post_init__(self) -> None:
        if not (self.color and self.linestyle and self.marker):
            raise ValueError(f"variant {self.name!r} needs a plot colour and line style")


# Styles that tell the variants apart in colour, for colour-blind readers and printed in grey: black,
# Okabe & Ito's orange and blue (colour-blind safe; greyscale lightness 0, 63 % and 34 %), three line
# styles and three marker shapes (plots.py draws the markers sparsely).
REGISTRY: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant("int_over_com", "Hierarchy (Int. over CoM)", ("int", "com"), True, "#0072B2", "-.", 2, "^"),
        Variant("com_over_int", "Hierarchy (CoM over Int.)", ("com", "int"), True, "#E69F00", "--", 1, "s"),
        Variant("hro", "HRO-approach", ("int", "com"), False, "black", "-", 0, "o"),
    )
}
VARIANTS: tuple[str, ...] = tuple(REGISTRY)  # int_over_com, com_over_int, hro: the tables' column order


def get_variant(name: str) -> Variant:
    if name not in REGISTRY:
        raise HwbcError(f"unknown variant '{name}' (valid: {', '.join(REGISTRY)})")
    return REGISTRY[name]


def legend_order(names: list[str] | tuple[str, ...]) -> list[Variant]:
    """The named variants in the paper's legend order."""
    return sorted((get_variant(n) for n in names), key=lambda v: v.legend_rank)
