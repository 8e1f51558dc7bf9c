"""Plot every basis family of the shared basis module, one panel each, like the sketches in the notes."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)

from core import basis  # noqa: E402

SAMPLES = 201
SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def polynomial_text(coefficients: list[Fraction]) -> str:
    """``[2, -3, 0, 1]`` (highest power first) as ``2t³ − 3t² + 1``."""
    terms = []
    degree = len(coefficients) - 1
    for index, coefficient in enumerate(coefficients):
        if coefficient == 0:
            continue
        power = degree - index
        magnitude = abs(coefficient)
        variable = "" if power == 0 else "t" if power == 1 else "t" + str(power).translate(SUPERSCRIPTS)
        number = "" if magnitude == 1 and variable else str(magnitude)
        if "/" in number and variable:
            number += " "
        terms.append(("−" if coefficient < 0 else "+", number + variable))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    text = ("−" if first_sign == "−" else "") + first
    return text + "".join(f" {sign} {term}" for sign, term in terms[1:])


def _panels() -> list[tuple[basis.Basis, str, bool]]:
    """(basis, title, show formulas) for each panel, in the order of the notes."""
    families = list(basis.families())
    panels = [(family, family.name, True) for family in families]
    panels.insert(5, (basis.cardinal(Fraction(1, 2)), "Cardinal, tension ½", True))
    panels.append((basis.bernstein(6), "Bernstein, degree 6", False))
    return panels


def _draw(axes, family: basis.Basis, title: str, show_formulas: bool) -> None:
    ts = [index / (SAMPLES - 1) for index in range(SAMPLES)]
    values = [family.functions(t) for t in ts]
    columns = list(zip(*family.matrix))
    for index, label in enumerate(family.geometry):
        curve = [row[index] for row in values]
        name = f"{label}: {polynomial_text(list(columns[index]))}" if show_formulas else label
        axes.plot(ts, curve, linewidth=1.8, label=name)
    point_weights = [i for i, label in enumerate(family.geometry) if "'" not in label]
    total = [sum(row[i] for i in point_weights) for row in values]
    axes.plot(ts, total, color="0.4", linestyle="--", linewidth=1, label="sum of point weights")
    axes.axhline(0, color="0.75", linewidth=0.8)
    axes.set_title(title, fontsize=12, fontweight="bold")
    axes.set_xlabel("t")
    axes.set_ylabel("b(t)")
    axes.set_xlim(0, 1)
    axes.grid(alpha=0.3)
    axes.legend(
        title="weight of", fontsize=9, title_fontsize=9, loc="upper center",
        bbox_to_anchor=(0.5, -0.16), ncol=2 if len(family.geometry) > 4 else 1, frameon=False,
    )


def plot_basis_functions(path: Path) -> Path:
    """Write one figure with a panel per basis family to ``path`` (PNG) and return the path."""
    panels = _panels()
    columns = 4
    rows = -(-len(panels) // columns)
    figure, grid = plt.subplots(rows, columns, figsize=(5.2 * columns, 5.6 * rows), squeeze=False)
    for axes, (family, title, show_formulas) in zip(grid.flat, panels):
        _draw(axes, family, title, show_formulas)
    for axes in list(grid.flat)[len(panels):]:
        axes.set_visible(False)
    figure.suptitle("KeyRig basis functions: x(t) = T · M · G", fontsize=15)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
