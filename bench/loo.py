"""Leave-one-figure-out: every rule and tuned constant chosen on the other shared figures, then
the figure left out scored with them.

    python bench/loo.py [--out FILE]

Each joint class (the part's name without its side) has options: the seam centroid, and the
shape rules (centre_from) with the values of the one constant each tunes. Every option is run on
every figure with the other classes on the seam. A shape option replaces the seam for a class
only when, on the figures it is chosen from, (a) all but at most SPARE_FIGURES of them author the class
(7 of 9), (b) it beats the seam for the class on all but at most SPARE_FIGURES of them (a figure where it
gives the seam's own centres is no win), and (c) its mean error over them is the lowest. The
rules shipped in schemas/poser-parts.tsv are this choice on all the figures, kept only where the
choice also wins on leave-one-out.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable

import numpy as np

from scoring import SharedFigure, emit, errors, literal_centres, shared_figures  # noqa: E402 (puts the repo on the path)

import pelvis  # noqa: E402
from converter import tables  # noqa: E402
from converter.extract_joints import DEFAULT_RULES, extract_joints  # noqa: E402
from support.robustness import joint_class  # noqa: E402

SPARE_FIGURES = 2  # of the figures a rule is chosen on, this many may not author its class, or it may not beat the seam on them
SAME = 1e-9  # centres this close (in % of the height) are the same
SEAM = "seam"
# the seam machinery's settings, chosen as a whole: a loose seam's boundary set that leaves more of
# its ring empty than arc_gap round the parent's section touches on one side only
SETTINGS = [(("arc_gap", np.inf),), *((("arc_gap", np.radians(d)),) for d in (90, 120, 150, 180))]
# a class whose centre another class's centre enters: the toe's 'dorsal' looks at the ankle, the
# thigh's bound at the knee and the ankle; such classes are never varied in the same run
DEPENDS = {("Toe", "Foot"), ("Thigh", "Shin"), ("Thigh", "Foot")}


@dataclasses.dataclass(frozen=True)
class Option:
    """One way to find a class's joints: a centre_from, constants of JointRules, or a function of
    the figure that gives the class's centres (a rule measured here only)."""

    cls: str
    label: str
    centre_from: str = "seam"
    rules: tuple[tuple[str, object], ...] = ()
    compute: Callable | None = None

    @property
    def is_seam(self) -> bool:
        return self.centre_from == "seam" and not self.rules and self.compute is None


def _swept(cls: str, how: str, constant: str | None, values=(None,), **fixed) -> list[Option]:
    return [Option(cls, how if constant is None else f"{how} {constant}={value:g}", how.split()[0],
                   tuple(fixed.items()) + (() if constant is None else ((constant, value),)))
            for value in values]


def _regression(name: str) -> Option:
    def compute(shared: SharedFigure, figure) -> dict[str, np.ndarray]:
        return pelvis.regression_centres(figure, name, shared.metres_per_unit)
    return Option("Thigh", name, "seam", (("bound_limbs", False),), compute)


def options() -> dict[str, list[Option]]:
    """Each class's options, the seam first."""
    found = {
        "Shldr": [*_swept("Shldr", "socket", "socket_side", (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)),
                  *_swept("Shldr", "sphere", None)],
        "Thigh": [*_swept("Thigh", "axis", "axis_depth", (0.6, 0.7, 0.8, 0.9, 1.0), bound_limbs=True),
                  *_swept("Thigh", "axis unbound", "axis_depth", (0.8,)),
                  *_swept("Thigh", "sphere", None, bound_limbs=True),
                  Option("Thigh", "seam bound", "seam", (("bound_limbs", True),)),
                  _regression("bell"), _regression("harrington")],
        "ForeArm": _swept("ForeArm", "ends", None),
        "Shin": _swept("Shin", "ends", None),
        "Hand": _swept("Hand", "section", None),
        "Foot": _swept("Foot", "section", None),
        "Toe": _swept("Toe", "dorsal", "dorsal_band", (0.2, 0.3, 0.4, 0.5)),
        "chest": _swept("chest", "section", None),
        "head": _swept("head", "section", None),
    }
    # the seam, unbounded: the thigh's bound is one of its options
    return {cls: [Option(cls, SEAM, "seam", (("bound_limbs", False),) if cls == "Thigh" else ())] + found[cls]
            for cls in found}


def _related(a: str, b: str) -> bool:
    return a == b or (a, b) in DEPENDS or (b, a) in DEPENDS


def schedule(choices: dict[str, list[Option]]) -> list[dict[str, Option]]:
    """The options packed into runs: each run varies each class at most once, and no two classes
    of which one looks at the other."""
    runs: list[dict[str, Option]] = [{}]
    for cls, listed in choices.items():
        for option in listed[1:]:
            run = next((r for r in runs[1:] if not any(_related(cls, other) for other in r)), None)
            if run is None:
                run = {}
                runs.append(run)
            run[cls] = option
    return runs


def configured(shared: SharedFigure, chosen: dict[str, Option], setting=()) -> dict[str, np.ndarray]:
    """The figure's joint centres with each class as chosen (the seam where none is), by part."""
    figure = shared.figure
    parts = {name: dataclasses.replace(part, centre_from=chosen[joint_class(name)].centre_from
                                       if joint_class(name) in chosen else "seam")
             for name, part in figure.parts.items()}
    figure = dataclasses.replace(figure, parts=parts)
    settings = {"bound_limbs": False, **dict(setting)}
    for option in chosen.values():
        settings.update(option.rules)
    centres = {n: j.centre for n, j in extract_joints(figure, rules=dataclasses.replace(DEFAULT_RULES, **settings)).joints.items()}
    for option in chosen.values():
        if option.compute is not None:
            centres.update(option.compute(shared, figure))
    return centres


@dataclasses.dataclass
class Measured:
    """Every option's errors on every figure, with the seam machinery set by ``setting``:
    (figure, class, label) -> {part: % of height}."""

    figures: list[SharedFigure]
    choices: dict[str, list[Option]]
    found: dict[tuple[str, str, str], dict[str, float]]
    setting: tuple[tuple[str, object], ...] = ()

    def class_error(self, figure: str, option: Option) -> float | None:
        """The figure's mean error over the class's joints with the option; None when it authors none."""
        found = self.found.get((figure, option.cls, option.label))
        return float(np.mean(list(found.values()))) if found else None

    def same_as_seam(self, figure: str, option: Option) -> bool:
        seam = self.found[(figure, option.cls, self.choices[option.cls][0].label)]
        return all(abs(seam[p] - e) < SAME for p, e in self.found[(figure, option.cls, option.label)].items())

    def figure_error(self, figure: str, chosen: dict[str, Option]) -> float:
        """The figure's mean error over all its joints, each class as chosen (the seam where none is)."""
        found = []
        for (name, cls, label), errors_here in self.found.items():
            if name == figure and label == (chosen[cls].label if cls in chosen else SEAM):
                found.extend(errors_here.values())
        return float(np.mean(found))


def measure(figures: list[SharedFigure], choices: dict[str, list[Option]] | None = None,
            setting: tuple[tuple[str, object], ...] = ()) -> Measured:
    """Run every option on every figure, with the seam machinery's constants as ``setting`` has them."""
    choices = options() if choices is None else choices
    found = {}
    for run in schedule(choices):
        for shared in figures:
            found_here = errors(configured(shared, run, setting), shared.scored_truth(), shared.height)
            for cls in {joint_class(p) for p in found_here}:
                if cls in run or not run:  # the seam's errors come from the run that varies nothing
                    label = run[cls].label if cls in run else SEAM
                    found[(shared.name, cls, label)] = {p: e for p, e in found_here.items() if joint_class(p) == cls}
    return Measured(figures, choices, found, setting)


def choose(measured: Measured, names: list[str]) -> tuple[dict[str, Option], dict[str, str]]:
    """Each class's option chosen on the named figures, and why."""
    chosen, why = {}, {}
    for cls, listed in measured.choices.items():
        seam = listed[0]
        authors = [n for n in names if measured.class_error(n, seam) is not None]
        chosen[cls] = seam
        if len(authors) < len(names) - SPARE_FIGURES:
            why[cls] = f"seam: {len(authors)} of {len(names)} figures author it"
            continue
        score = lambda o: float(np.mean([measured.class_error(n, o) for n in authors]))  # noqa: E731
        wins = {o.label: sum(measured.class_error(n, o) < measured.class_error(n, seam) and
                             not measured.same_as_seam(n, o) for n in authors) for o in listed[1:]}
        eligible = [o for o in listed[1:] if wins[o.label] >= len(names) - SPARE_FIGURES]
        best = min(eligible, key=score, default=None)
        if best is not None and score(best) < score(seam):
            chosen[cls] = best
            why[cls] = f"{best.label}: beats the seam on {wins[best.label]} of {len(names)}, {score(best):.2f} against {score(seam):.2f}"
        else:
            top = max(listed[1:], key=lambda o: (wins[o.label], -score(o)))
            why[cls] = f"seam: the best shape rule, {top.label}, beats it on {wins[top.label]} of {len(names)}"
    return chosen, why


def choose_setting(measured: list[Measured], names: list[str]) -> tuple[Measured, dict[str, Option], dict[str, str]]:
    """Of the seam machinery's settings, the one whose class choices on the named figures give
    them the lowest mean error, with those choices."""
    def score(m: Measured) -> float:
        chosen, _ = choose(m, names)
        return float(np.mean([m.figure_error(n, chosen) for n in names]))
    best = min(measured, key=score)
    return (best, *choose(best, names))


@dataclasses.dataclass
class Fold:
    figure: str
    chosen: dict[str, Option]
    found: dict[str, float]  # the left-out figure's errors with the options chosen without it
    literal: dict[str, float]
    setting: tuple[tuple[str, object], ...] = ()


def leave_one_out(measured: list[Measured]) -> list[Fold]:
    """Each figure scored with the setting and options chosen on the others."""
    folds = []
    figures = measured[0].figures
    names = [f.name for f in figures]
    for shared in figures:
        setting, chosen, _ = choose_setting(measured, [n for n in names if n != shared.name])
        truth = shared.scored_truth()
        folds.append(Fold(shared.name, chosen, errors(configured(shared, chosen, setting.setting), truth, shared.height),
                          errors(literal_centres(shared.figure), truth, shared.height), setting.setting))
    return folds


def class_gain(folds: list[Fold], measured: list[Measured]) -> dict[str, tuple[float, float]]:
    """Per class, the left-out figures' mean error with the options chosen without them, and on
    the seam (with the seam setting each fold chose)."""
    by_setting = {m.setting: m for m in measured}
    gains = {}
    for cls, listed in measured[0].choices.items():
        chosen, seam = [], []
        for fold in folds:
            here = [e for p, e in fold.found.items() if joint_class(p) == cls]
            if here:
                chosen.append(np.mean(here))
                seam.append(by_setting[fold.setting].class_error(fold.figure, listed[0]))
        gains[cls] = (float(np.mean(chosen)), float(np.mean(seam)))
    return gains


def markdown(folds: list[Fold]) -> str:
    """The headline table: each left-out figure's median and worst joint, against the literal method's."""
    lines = ["| figure left out | literal median / worst | left-out median / worst (joint) | median ratio | seam setting |",
             "|---|---|---|---|---|"]
    for fold in folds:
        worst = max(fold.found, key=fold.found.get)
        lit, own = np.median(list(fold.literal.values())), np.median(list(fold.found.values()))
        lines.append(f"| {fold.figure} | {lit:.2f} / {max(fold.literal.values()):.2f} | {own:.2f} / "
                     f"{fold.found[worst]:.2f} ({worst}) | {own / lit:.2f} | {setting_label(fold.setting)} |")
    return "\n".join(lines) + "\n"


def setting_label(setting) -> str:
    """A seam setting as words: the arc gap in degrees."""
    gap = dict(setting).get("arc_gap", np.inf)
    return "no arc check" if not np.isfinite(gap) else f"arc gap {np.degrees(gap):.0f}°"


def choice_table(chosen: dict[str, Option], why: dict[str, str], folds: list[Fold],
                 gains: dict[str, tuple[float, float]]) -> str:
    """Per class: the choice on all the figures, how often each fold made it, and the left-out gain."""
    lines = ["| class | chosen on all figures | folds that chose it | left-out mean, chosen / seam | why |",
             "|---|---|---|---|---|"]
    for cls, option in chosen.items():
        agree = sum(f.chosen[cls].label == option.label for f in folds)
        lines.append(f"| {cls} | {option.label} | {agree} of {len(folds)} | {gains[cls][0]:.2f} / {gains[cls][1]:.2f} | {why[cls]} |")
    return "\n".join(lines) + "\n"


def shipped_differences(setting, chosen: dict[str, Option]) -> list[str]:
    """How the rules the converter ships (poser-parts.tsv, DEFAULT_RULES) differ from a choice."""
    table = tables.poser_parts("1.0")
    found = [f"{key} is {getattr(DEFAULT_RULES, key):g}, chosen {float(value):g}" for key, value in setting
             if getattr(DEFAULT_RULES, key) != value]
    for cls, option in chosen.items():
        shipped = {row.centre_from for name, row in table.items() if joint_class(name) == cls}
        if shipped != {option.centre_from}:
            found.append(f"{cls} ships {'/'.join(sorted(shipped))}, chosen {option.centre_from}")
        found += [f"{cls}: {key} is {getattr(DEFAULT_RULES, key):g}, chosen {value:g}" for key, value in option.rules
                  if key != "bound_limbs" and getattr(DEFAULT_RULES, key) != value]
        if cls == "Thigh" and dict(option.rules).get("bound_limbs", False) != DEFAULT_RULES.bound_limbs:
            found.append(f"Thigh: bound_limbs is {DEFAULT_RULES.bound_limbs}, chosen the other")
    return found


def report(figures: list[SharedFigure]) -> tuple[str, list[Fold]]:
    """The leave-one-out table, the choice on all the figures, and how the shipped rules differ from it."""
    measured = [measure(figures, setting=setting) for setting in SETTINGS]
    folds = leave_one_out(measured)
    best, chosen, why = choose_setting(measured, [f.name for f in figures])
    differences = shipped_differences(best.setting, chosen)
    shipped = ("The converter ships this choice.\n" if not differences else
               "**The converter's rules differ from this choice:** " + "; ".join(differences) + ".\n")
    text = (markdown(folds) + f"\nThe seam setting chosen on all the figures: {setting_label(best.setting)}.\n\n"
            + choice_table(chosen, why, folds, class_gain(folds, measured)) + "\n" + shipped)
    return text, folds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out")
    args = parser.parse_args(argv)
    text, _ = report(shared_figures())
    emit(text, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
