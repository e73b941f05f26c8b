"""The results page: every measured (scene, method) against the paper, each number marked reproduced or not.

Input: the `summary.json` files of the results folders (`ghgg.analysis.summary.write_summary`). For each scene and method
the page gives the first iterations at which the smoothed median test success reaches 0.8 and 0.9, and the final
smoothed median, beside the paper's, and judges each against the paper's 25-75 % band (its quartile curves,
smoothed as the medians are):

- **first iteration ≥ t**: reproduced when ours lies between the iteration where the paper's 75 % curve first
  reaches t and the one where its 25 % curve does (no upper end when the 25 % curve never gets there; when even
  the 75 % curve never does, reproduced means ours never does either);
- **final**: our final smoothed median, at our last iteration F, within the paper's band at F, widened by
  `FINAL_TOLERANCE` (one test evaluation is 100 episodes, so success moves in steps of 0.01).

A judgement that more iterations could still change is "pending" (a run still going, or runs shorter than the
paper's band needs).

    ghgg report results/{labyrinth,pick_noobstacle/finger_start,pick_obstacle/finger_start,pick_and_throw}/summary.json \
        --out results/README.md --readme README.md

Without --out the page goes to out/results.md (the committed page is written only when --out names it). With
--readme, the part of that file between the `RESULTS_START` and `RESULTS_END` markers is replaced by the table.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ghgg.analysis.summary import (
    METHODS,
    SCENE_ORDER,
    SMOOTH_WINDOW,
    first_reaching,
    moving_average,
    paper_curve,
    paper_curves,
    split_setting,
)

FINAL_TOLERANCE = 0.02
JUDGED_THRESHOLDS = (0.8, 0.9)
RESULTS_START = "<!-- results table: made by `ghgg report`, do not edit by hand -->"
RESULTS_END = "<!-- end of results table -->"
MARKS = {"reproduced": "✓", "not reproduced": "✗", "pending": "…"}
METHOD_NAMES = {"ghgg": "G-HGG", "hgg": "HGG", "her": "HER", "ldhgg": "LD-HGG"}


@dataclass(frozen=True)
class Verdict:
    """One judged number: ours, the paper's, its band, and the judgement (a key of MARKS)."""

    ours: str
    paper: str
    band: str
    judgement: str

    def cell(self) -> str:
        return f"{self.ours} / {self.paper} ({self.band}) {MARKS[self.judgement]}"


def _iteration(value: int | None) -> str:
    return "never" if value is None else str(value)


def judge_first(ours: int | None, completed: int, finished: bool, band_low: int | None, band_high: int | None,
                paper: int | None) -> Verdict:
    """Our first iteration at a threshold against the paper's band of first iterations [band_low, band_high].

    completed: the iterations every run has done; finished: whether the runs are at their planned length.
    band_low: where the paper's 75 % curve first reaches the threshold; band_high: where its 25 % curve does
    (None: never, within the paper's iterations).
    """
    band = "band: never" if band_low is None else f"band {band_low}–{_iteration(band_high)}"
    if band_low is None:  # the paper never gets there: neither must we, to the end of our runs
        judgement = "not reproduced" if ours is not None else "reproduced" if finished else "pending"
    elif ours is not None:
        judgement = "reproduced" if band_low <= ours and (band_high is None or ours <= band_high) else "not reproduced"
    elif band_high is not None and completed >= band_high:
        judgement = "not reproduced"
    elif band_high is None and completed >= band_low:
        judgement = "reproduced"  # a quarter of the paper's runs never get there, so any later first is in the band
    elif finished:
        judgement = "reproduced"  # our runs end before the band does: not there yet, and nor is a quarter of the paper's
    else:
        judgement = "pending"
    return Verdict(_iteration(ours), _iteration(paper), band, judgement)


def judge_final(ours: float | None, at: int, finished: bool, paper_curve_: dict[str, np.ndarray],
                window: int = SMOOTH_WINDOW) -> Verdict:
    """Our final smoothed median at iteration `at` against the paper's band there, smoothed over `window` as ours."""
    iterations = paper_curve_["iteration"]
    index = int(np.searchsorted(iterations, min(at, int(iterations[-1]))))
    median, q25, q75 = (moving_average(paper_curve_[k], window)[index] for k in ("median", "q25", "q75"))
    inside = ours is not None and q25 - FINAL_TOLERANCE <= ours <= q75 + FINAL_TOLERANCE
    judgement = "pending" if not finished else ("reproduced" if inside else "not reproduced")
    return Verdict("–" if ours is None else f"{ours:.2f}", f"{median:.2f}", f"band {q25:.2f}–{q75:.2f}", judgement)


def judge_setting(scene: str, method: str, stats: dict[str, Any]) -> dict[str, Any] | None:
    """Verdicts of one (scene, method) summary entry, or None when the paper has no curve for it."""
    curve = paper_curve(scene, method)
    if curve is None:
        return None
    completed = int(stats["iterations_completed"])
    planned = max(int(n) for n in stats["iterations_planned"])
    finished = completed >= planned
    window = int(stats.get("smoothing_window", SMOOTH_WINDOW))
    smoothed = {k: moving_average(curve[k], window) for k in ("median", "q25", "q75")}
    first = {}
    for t in JUDGED_THRESHOLDS:
        band_low = first_reaching(curve["iteration"], smoothed["q75"], t)
        band_high = first_reaching(curve["iteration"], smoothed["q25"], t)
        paper = first_reaching(curve["iteration"], smoothed["median"], t)
        first[t] = judge_first(stats["first_iteration"][f"{t:g}"], completed, finished, band_low, band_high, paper)
    final = judge_final(stats["final_median_smoothed"], completed, finished, curve, window)
    return {"runs": stats["runs"], "seeds": stats["seeds"], "completed": completed, "planned": planned,
            "first": first, "final": final}


def load_summaries(paths: Sequence[str | Path]) -> dict[str, dict[str, tuple[Path, dict[str, Any]]]]:
    """{scene: {method: (summary file, its entry)}} from summary.json files; a setting in two files is an error."""
    settings: dict[str, dict[str, tuple[Path, dict[str, Any]]]] = {}
    for path in map(Path, paths):
        try:
            summary = json.loads(path.read_text())
            scenes = summary["scenes"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{path}: not a ghgg summary.json ({error})") from None
        for scene, methods in scenes.items():
            for method, stats in methods.items():
                if method in settings.get(scene, {}):
                    raise ValueError(f"{scene} {method} is summarised twice: in {settings[scene][method][0]} "
                                     f"and {path}; give each setting's summary once")
                window = summary.get("smoothing", {}).get("window", SMOOTH_WINDOW)
                settings.setdefault(scene, {})[method] = (path, {**stats, "smoothing_window": window})
    return settings


def results_table(settings: dict[str, dict[str, tuple[Path, dict[str, Any]]]], *, link_root: Path) -> str:
    """The markdown table: every setting of the paper (measured or not yet), paper scenes first; links to the
    results folders relative to link_root."""
    lines = ["| scene | method | seeds | first ≥ 0.8: ours / paper (band) | first ≥ 0.9: ours / paper (band) "
             "| final: ours / paper (band) |", "|---|---|---|---|---|---|"]
    order = {name: i for i, name in enumerate(SCENE_ORDER)}
    method_order = {name: i for i, name in enumerate(METHODS)}
    keys = {(scene, method) for scene, method in paper_curves()} | {
        (scene, method) for scene, methods in settings.items() for method in methods}
    for scene, method in sorted(keys, key=lambda k: (order.get(k[0], len(order)), k[0],
                                                      method_order.get(k[1], len(method_order)))):
        name = METHOD_NAMES.get(method, method)
        if method not in settings.get(scene, {}):
            lines.append(f"| {scene} | {name} | – | not run yet | | |")
            continue
        path, stats = settings[scene][method]
        verdict = judge_setting(scene, method, stats)
        if verdict is None:
            continue  # not a setting of the paper
        link = _folder_link(path, link_root)
        progress = "" if verdict["completed"] >= verdict["planned"] else \
            f", {verdict['completed']}/{verdict['planned']} it."
        lines.append(f"| [{scene}]({link}/) | {name} | {verdict['runs']}{progress} | "
                     f"{verdict['first'][0.8].cell()} | {verdict['first'][0.9].cell()} | "
                     f"at it. {verdict['completed']}: {verdict['final'].cell()} |")
    return "\n".join(lines)


def _folder_link(summary_path: Path, link_root: Path) -> str:
    """The summary's folder relative to link_root, so that the page's links work wherever it lies (out/results.md as
    much as results/README.md)."""
    return Path(os.path.relpath(Path(summary_path).parent.resolve(), link_root.resolve())).as_posix()


def _first_cell(entry: dict[str, Any] | None, threshold: str) -> str:
    return "–" if not entry else _iteration(entry["first_iteration"][threshold])


def _final_cell(entry: dict[str, Any] | None) -> str:
    value = entry and entry["final_median_smoothed"]
    return "–" if value is None else f"{value:.2f} at {entry['iterations_completed']}"


def recipe_table(settings: dict[str, dict[str, tuple[Path, dict[str, Any]]]], *, link_root: Path) -> str | None:
    """The markdown table of the runs of other recipes than the paper's (`--preset plus`), each beside the paper
    recipe's runs of the same scene and method in the summaries and beside the paper; None when there are none."""
    lines = ["| scene | method | recipe | seeds | first ≥ 0.8: recipe / paper recipe / paper | first ≥ 0.9: recipe / "
             "paper recipe / paper | first 0.9, recipe ÷ paper recipe | final: recipe / paper recipe |",
             "|---|---|---|---|---|---|---|---|"]
    order = {name: i for i, name in enumerate(SCENE_ORDER)}
    rows = sorted(((scene, key) for scene, methods in settings.items() for key in methods
                   if split_setting(key)[1] != "paper"), key=lambda k: (order.get(k[0], len(order)), k))
    for scene, key in rows:
        method, preset = split_setting(key)
        path, stats = settings[scene][key]
        base = settings[scene].get(method, (None, None))[1]
        paper = stats.get("paper") or {}
        ratio = "–"
        if base and stats["first_iteration"]["0.9"] and base["first_iteration"]["0.9"]:
            ratio = f"{stats['first_iteration']['0.9'] / base['first_iteration']['0.9']:.2f}"
        first = {t: " / ".join(_first_cell(entry, t) for entry in (stats, base, paper)) for t in ("0.8", "0.9")}
        lines.append(f"| [{scene}]({_folder_link(path, link_root)}/) | {METHOD_NAMES.get(method, method)} | "
                     f"{preset} | {stats['runs']} | {first['0.8']} | {first['0.9']} | {ratio} | "
                     f"{_final_cell(stats)} / {_final_cell(base)} |")
    return "\n".join(lines) if rows else None


RECIPES_INTRO = """## Other recipes

Runs of another recipe than the paper's (`ghgg train --preset plus`), each beside the runs of the paper recipe of
the same scene and method among these summaries ("paper recipe", "–" where there are none) and the paper's median;
the same smoothing. "Recipe ÷ paper recipe": the recipe's first iteration at 0.9 over the paper recipe's (0.5: in
half the iterations). Not judged against the paper's band: these runs are not the paper's setting.
"""


PAGE_INTRO = """# Results against the paper

Made by `ghgg report` from the summaries of the results folders; do not edit by hand. Each number is the
smoothed median over seeds (centred moving average over 5 iterations, `ghgg.analysis.summary`) beside the paper's median
of 5 runs, and is judged against the paper's 25–75 % band (its quartile curves, smoothed the same way):
✓ reproduced, ✗ not, … pending (runs still going or not long enough to tell). A first iteration is reproduced when
it lies between the iterations at which the paper's 75 % and 25 % curves first reach the threshold; a final value
when it lies within the paper's band at the same iteration (± 0.02). Our runs are shorter than the paper's
(300 iterations of FetchPushLabyrinth against 400, ...), so "final" is at our last iteration, and a paper
threshold first reached after it is judged on what our runs show by then.
"""


def write_report(summaries: Sequence[str | Path], out: str | Path, readme: str | Path | None = None) -> str:
    """Write the results page to `out` (and its table into `readme` between the markers); returns the table."""
    out = Path(out)
    settings = load_summaries(summaries)
    table = results_table(settings, link_root=out.parent)
    recipes = recipe_table(settings, link_root=out.parent)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(PAGE_INTRO + "\n" + table + "\n" + ("" if recipes is None else f"\n{RECIPES_INTRO}\n{recipes}\n"))
    if readme is not None:
        readme = Path(readme)
        replace_between_markers(readme, RESULTS_START, RESULTS_END,
                                results_table(settings, link_root=readme.parent) + "\n")
    return table


def replace_between_markers(page: str | Path, start: str, end: str, text: str) -> None:
    """Replace what lies between the lines `start` and `end` of the file `page` with `text` (ending in a newline).

    Raises:
        ValueError: the page lacks either marker (it is left as it was).
    """
    page = Path(page)
    content = page.read_text()
    if start not in content or end not in content:
        raise ValueError(f"{page}: no markers; put the lines\n{start}\n{end}\nwhere the table should go")
    head, rest = content.split(start, 1)
    page.write_text(f"{head}{start}\n{text}{end}{rest.split(end, 1)[1]}")
