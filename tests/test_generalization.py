"""The issue's goals on figures the rules were not chosen on: leave-one-figure-out (bench/loo.py)
and the robustness suite (bench/robustness.py), on the shared figures. Slow: minutes each."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from conftest import REPO, require_shared, shared_models

sys.path.insert(0, str(REPO / "bench"))

LEFT_OUT_MEDIANS = {"Ru": (
    "Ru left out: its hips at the axis depth the other figures choose (0.7 radii) come 0.84 % from "
    "the authored ones, where 0.8 gives 0.42; its median is 0.62 against the literal 0.65 (bench/ACCURACY.md)")}
LEFT_OUT_WORST = {
    "makehuman": "MakeHuman's collars (4.50 %), head (3.42) and abdomen (2.75): its authors' conventions (bench/ACCURACY.md)",
    "Hyun": "Hyun's hips (2.58 %): its thighs are cut a whole radius above the joints (bench/ACCURACY.md)"}
# variants whose class medians move by at most GOAL points; the others are in bench/ACCURACY.md
STEADY = ("noise 0.1 %", "muscular")


def _marked(names, reasons):
    return [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=next(r for k, r in reasons.items() if n.endswith(k))))
            if any(n.endswith(k) for k in reasons) else n for n in names]


@pytest.fixture(scope="module")
def left_out():
    require_shared("models")
    import loo
    from scoring import shared_figures

    figures = shared_figures()
    measured = [loo.measure(figures, setting=setting) for setting in loo.SETTINGS]
    best, chosen, _ = loo.choose_setting(measured, [f.name for f in figures])
    return {fold.figure: fold for fold in loo.leave_one_out(measured)}, loo.shipped_differences(best.setting, chosen)


@pytest.mark.slow
def test_the_converter_ships_the_rules_chosen_on_all_the_figures(left_out):
    """poser-parts.tsv and DEFAULT_RULES are what bench/loo.py chooses on the nine figures."""
    _, differences = left_out
    assert differences == []


@pytest.mark.slow
@pytest.mark.parametrize("name", _marked(shared_models(), LEFT_OUT_MEDIANS))
def test_a_left_out_figures_median_is_under_0_8_of_the_literal_methods(name, left_out):
    fold = left_out[0][name]
    median, literal = np.median(list(fold.found.values())), np.median(list(fold.literal.values()))
    assert median <= 0.8 * literal, (median, literal)


@pytest.mark.slow
@pytest.mark.parametrize("name", _marked(shared_models(), LEFT_OUT_WORST))
def test_a_left_out_figures_worst_joint_is_within_2_5_percent(name, left_out):
    fold = left_out[0][name]
    worst = max(fold.found, key=fold.found.get)
    assert fold.found[worst] <= 2.5, (worst, fold.found[worst])


@pytest.mark.slow
@pytest.mark.parametrize("variant", STEADY)
def test_a_steady_variant_moves_no_class_median_by_more_than_0_3_points(variant):
    require_shared("models")
    import robustness
    from scoring import shared_figures

    base, moved = robustness.run(shared_figures(), names=[variant])
    shifts = {c: abs(np.median(moved[variant][c]) - np.median(base[c])) for c in base}
    assert max(shifts.values()) <= robustness.GOAL, shifts
