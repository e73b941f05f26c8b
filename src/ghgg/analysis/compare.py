"""Runs of one scene and method compared on one picture, with the numbers as rows: groups of runs (e.g. before and
after a correction) or single runs that differ in their rollout schedule.

    ghgg compare groups --out results/labyrinth/old_vs_new.png \\
        --group "before: gripper above the start, clip(r + γQ')" \\
            results/labyrinth/gripper_above_start/runs/FetchPushLabyrinth-ghgg-s* \\
        --group "authors' start and critic target" results/labyrinth/runs/FetchPushLabyrinth-ghgg-s*
    ghgg compare schedules results/labyrinth/gripper_above_start/runs/FetchPushLabyrinth-ghgg-s* \\
        results/labyrinth_schedule/runs/FetchPushLabyrinth-ghgg-s0 --out results/labyrinth_schedule/schedules.png

:func:`groups_figure`: each group's median over seeds with the 25-75 % band (both smoothed as in
`ghgg.analysis.summary`), with the paper's median and band of each method drawn; per group its method, the seeds,
the iterations every run completed, the first iterations at 0.5 / 0.8 / 0.9 of the smoothed median, the smoothed
median at iterations 100, 150, 200, 250, 300 and at the last iteration every run completed ("final"), and per run
its iterations, the same first iterations of its own smoothed curve and the iteration its curriculum stopped. The
groups share one scene; each group is of one method, and groups may differ in method (e.g. HGG, G-HGG and LD-HGG
on one scene).

:func:`schedules_figure`: each run on its own (5-iteration centred moving average of its test success), coloured
by its `rollout_batch`, with the paper's median; per run the seed, rollout_batch, stop iteration, the first
iteration where test success reaches 0.05 (unsmoothed) and where the smoothed curve reaches 0.5 / 0.8 / 0.9, and
the smoothed value at iterations 100, 150, 200, 250, 300.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ghgg.analysis.plots import METHOD_LABELS
from ghgg.analysis.summary import (
    SMOOTH_WINDOW,
    THRESHOLDS,
    CurveGroup,
    first_reaching,
    load_run,
    moving_average,
    paper_curve,
)
from ghgg.runs.rundir import load_run_config

__all__ = ["COMPARE_DPI", "groups_figure", "schedules_figure"]

COMPARE_DPI = 110
GROUP_COLORS = ("#9e9e9e", "#1f77b4", "#d62728", "#2ca02c")
# Blues for the default schedule, reds for the authors' one; a shade per run.
SCHEDULE_SHADES = {50: ("#08519c", "#4292c6", "#9ecae1"), 1: ("#d62728", "#fb6a4a", "#fcae91")}
CHECKPOINTS = (100, 150, 200, 250, 300)
PAPER_STYLES = ("--", ":", "-.")  # one per method with a paper curve


def _finish(ax: Axes) -> None:
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=9)


def _run_row(run) -> dict:
    """One run's own numbers: its length, stop iteration and first iterations of its smoothed test success."""
    smoothed = moving_average(run.test_success)
    return {"seed": run.seed, "iterations": len(run.iterations),
            "stop_iteration": run.stop_iteration or None,
            **{f"first_{t:g}": first_reaching(run.iterations, smoothed, t) for t in THRESHOLDS}}


def groups_figure(groups: Sequence[tuple[str, Sequence[str | Path]]]) -> tuple[Figure, list[dict]]:
    """The picture and the rows of groups of runs, each a (label, run directories) pair of one method; all of one scene.

    Raises:
        ValueError: no groups, more than the 4 colours, a group without runs, runs of several scenes, or a group of
            several methods.
    """
    if not groups or len(groups) > len(GROUP_COLORS):
        raise ValueError(f"--group: expected 1 to {len(GROUP_COLORS)} groups, found {len(groups)}")
    figure = Figure(figsize=(8, 5), layout="constrained")
    ax = figure.add_subplot()
    rows = []
    scenes: set[str] = set()
    methods: list[str] = []  # in the order of the groups, for the paper's curves and the title
    for color, (label, run_dirs) in zip(GROUP_COLORS, groups):
        if not run_dirs:
            raise ValueError(f"--group {label!r}: give its run directories after the label")
        runs = [load_run(Path(r)) for r in run_dirs]
        scenes |= {r.scene for r in runs}
        if len(scenes) != 1:
            raise ValueError(f"--group {label!r}: every run must be of one scene, found {', '.join(sorted(scenes))}")
        if len(group_methods := {r.method for r in runs}) != 1:
            raise ValueError(f"--group {label!r}: a group's runs must share one method, found "
                             f"{', '.join(sorted(group_methods))}")
        group = CurveGroup(runs[0].scene, runs[0].method, runs, SMOOTH_WINDOW)
        if group.method not in methods:
            methods.append(group.method)
        by_iteration = dict(zip(group.iterations.tolist(), group.median.tolist()))
        rows.append({"group": label, "method": group.method, "seeds": group.seeds, "iterations": group.completed,
                     **{f"first_{t:g}": first_reaching(group.iterations, group.median, t) for t in THRESHOLDS},
                     **{f"at_{i}": round(by_iteration[i], 3) for i in CHECKPOINTS if i in by_iteration},
                     "final": round(float(group.median[-1]), 3) if group.completed else None,
                     "runs": [_run_row(run) for run in runs]})
        ax.fill_between(group.iterations, group.q25, group.q75, color=color, alpha=0.2, lw=0)
        ax.plot(group.iterations, group.median, color=color, lw=2.0, label=f"{label} (median of {len(runs)})")
    [scene] = scenes
    method_names = [METHOD_LABELS.get(method, method) for method in methods]
    for style, method in zip(PAPER_STYLES, [m for m in methods if paper_curve(scene, m) is not None]):
        paper = paper_curve(scene, method)
        q25, q75 = (moving_average(paper[k]) for k in ("q25", "q75"))
        ax.fill_between(paper["iteration"], q25, q75, color="black", alpha=0.08, lw=0)
        which = f" {METHOD_LABELS.get(method, method)}" if len(methods) > 1 else ""
        ax.plot(paper["iteration"], moving_average(paper["median"]), color="black", ls=style, lw=1.4,
                label=f"paper{which} (median of 5)")
    ax.set(xlabel="iteration (50 episodes)", ylabel="test success (smoothed median, 25–75 % band)",
           ylim=(-0.02, 1.02), xlim=(0, max(r["iterations"] for r in rows)),
           title=f"{scene} · {' / '.join(method_names)}")
    _finish(ax)
    return figure, rows


def schedules_figure(run_dirs: Sequence[str | Path]) -> tuple[Figure, list[dict]]:
    """The picture and the rows of runs of one scene and method that differ in their rollout schedule."""
    if not run_dirs:
        raise ValueError("expected the run directories to compare")
    figure = Figure(figsize=(8, 5), layout="constrained")
    ax = figure.add_subplot()
    runs = [load_run(Path(run_dir)) for run_dir in run_dirs]
    if len(kinds := {(r.scene, r.method) for r in runs}) != 1:
        raise ValueError(f"the runs must share one scene and method, found "
                         f"{', '.join(' '.join(kind) for kind in sorted(kinds))}")
    rows = []
    for run in runs:
        rollout_batch = load_run_config(run.run_dir)[0].rollout_batch
        smoothed = moving_average(run.test_success)
        by_iteration = dict(zip(run.iterations.tolist(), smoothed.tolist()))
        rows.append({"run": run.run_dir.name, "seed": run.seed, "rollout_batch": rollout_batch,
                     "iterations": int(run.iterations[-1]), "stop_iteration": run.stop_iteration or None,
                     "first_0.05": first_reaching(run.iterations, run.test_success, 0.05),
                     **{f"first_{t:g}": first_reaching(run.iterations, smoothed, t) for t in THRESHOLDS},
                     **{f"at_{i}": round(by_iteration[i], 3) for i in CHECKPOINTS if i in by_iteration}})
        shades = SCHEDULE_SHADES.get(rollout_batch, ("#777777",))
        shade = shades[sum(r["rollout_batch"] == rollout_batch for r in rows[:-1]) % len(shades)]
        ax.plot(run.iterations, smoothed, color=shade, lw=2.0 if rollout_batch == 1 else 1.3,
                label=f"seed {run.seed}, rollout_batch={rollout_batch}")
    scene, method = runs[0].scene, runs[0].method
    paper = paper_curve(scene, method)
    if paper is not None:
        ax.plot(paper["iteration"], paper["median"], "k--", lw=1.5, label="paper, median of 5")
    ax.set(xlabel="iteration", ylabel="test success rate (5-iteration moving average)", ylim=(-0.02, 1.02),
           xlim=(0, max(r["iterations"] for r in rows)),
           title=f"{scene} · {METHOD_LABELS.get(method, method)} · rollout schedules")
    _finish(ax)
    return figure, rows
