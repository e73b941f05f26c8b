"""Results of runs, grouped by scene and method, next to the paper's: thresholds reached, final and best success.

A group is every run directory of one (scene, method); its curve is, per iteration, the median of the runs'
``test_success`` over seeds (and the 25 % and 75 % quantiles, linear interpolation), over the iterations that
every run of the group has completed (runs of different lengths are cut to the common iterations).

Smoothing (the paper's "lightly smoothed" curves): a **centred moving average over 5 iterations**, applied to
the median (and the quantiles) after taking it over seeds; the value at iteration i is the mean of iterations
i-2 … i+2. At the two ends the window is cut to the iterations that exist (iteration 1 averages 1-3, the last
iteration the last 3). Being centred, it does not delay a rise, but it looks 2 iterations ahead, so the first
crossing of a run still in progress can move by an iteration or two when it continues. ``smooth=1`` switches
smoothing off.

The paper's numbers are computed in the same way from ``ghgg/data/paper_curves.csv`` (the per-iteration
median and quartiles of the authors' logs, 5 runs per setting). That file is already smoothed, and more than
"lightly": it is the median over the 5 runs of each run's 15-iteration centred moving average (21 for
FetchPickAndThrow), as matching the authors' per-run logs shows (results/paper_runs/). Read without further
smoothing (``first_iteration_unsmoothed``) it reproduces the published
table (FetchPushLabyrinth G-HGG 120 / 164 / 240 against 120 / 165 / 240: the file holds exactly 0.800 at 164,
and "reaches" here means >=); smoothed once more, every first iteration stays within 3 of the table
(120 / 164 / 242), and the final values (0.96, 0.57, ...) are the file's last row, as in the table.

Command line::

    ghgg summary RUN_DIR... [--out summary.json] [--smooth 5]
    ghgg summary --paper            # the paper's numbers for all twelve settings

A RUN_DIR that holds no config.json but folders with one (e.g. a sweep root) stands for those runs.

Which code and machine made each run comes from its provenance.json (written by runs made since it was
introduced): the git commit (``commit``, marked "+ uncommitted changes" where ``dirty`` is true) and the machine
(``host`` and ``cpu``). A run without the file, or without one of the fields, gives "not recorded"; the summary
lists them per setting (aligned with the seeds) and, in ``made_by``, every commit and machine with its runs.
"""

from __future__ import annotations

import csv
import functools
import io
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ghgg import __version__
from ghgg.runs.rundir import PROVENANCE_FILE, RunDirectoryError, load_run_config, read_progress

__all__ = [
    "METHODS",
    "NOT_RECORDED",
    "PROVENANCE_FILE",
    "SMOOTH_WINDOW",
    "THRESHOLDS",
    "CurveGroup",
    "RunCurve",
    "curve_groups",
    "curve_stats",
    "find_runs",
    "first_reaching",
    "load_run",
    "moving_average",
    "paper_curve",
    "paper_curves",
    "paper_numbers",
    "paper_summary",
    "read_provenance",
    "summarize",
    "write_summary",
]

SMOOTH_WINDOW = 5
"""Iterations in the centred moving average (odd)."""
THRESHOLDS = (0.5, 0.8, 0.9)
"""Success rates whose first iteration is reported (the paper's table)."""
METHODS = ("ghgg", "hgg", "her", "ldhgg")
"""Method order in summaries and plots."""
SCENE_ORDER = ("FetchPushLabyrinth", "FetchPickObstacle", "FetchPickNoObstacle", "FetchPickAndThrow",
               "FetchPush", "FetchPickAndPlace")
_TOLERANCE = 1e-9  # a smoothed 0.8 may come out as 0.7999999999999999
NOT_RECORDED = "not recorded"


def setting_key(method: str, preset: str = "paper") -> str:
    """How summaries and plots name a method run from a recipe: "ghgg" with the paper's (the default), "ghgg+plus"
    with `--preset plus`, so that runs of two recipes are never one median."""
    return method if preset == "paper" else f"{method}+{preset}"


def split_setting(key: str) -> tuple[str, str]:
    """(method, preset) of a `setting_key`."""
    method, _, preset = key.partition("+")
    return method, preset or "paper"


# ----------------------------------------------------------------------------------------------- curves

def moving_average(values: np.ndarray, window: int = SMOOTH_WINDOW) -> np.ndarray:
    """Centred moving average of `values` [..., n] along the last axis over `window` (odd) iterations; at the
    ends the window is cut to the iterations that exist. ``window=1`` returns a float copy."""
    values = np.asarray(values, float)
    if not isinstance(window, (int, np.integer)) or window < 1 or window % 2 == 0:
        raise ValueError(f"smoothing: expected an odd window >= 1, found {window!r}")
    n = values.shape[-1]
    if window == 1 or n == 0:
        return values.copy()
    half = window // 2
    index = np.arange(n)
    low, high = np.maximum(index - half, 0), np.minimum(index + half + 1, n)
    zero = np.zeros(values.shape[:-1] + (1,))
    cumulative = np.concatenate([zero, np.cumsum(values, axis=-1)], axis=-1)
    return (cumulative[..., high] - cumulative[..., low]) / (high - low)


def first_reaching(iterations: np.ndarray, values: np.ndarray, threshold: float) -> int | None:
    """The first iteration whose value is >= `threshold` (None if none is)."""
    hits = np.flatnonzero(np.asarray(values, float) >= threshold - _TOLERANCE)
    return int(np.asarray(iterations)[hits[0]]) if len(hits) else None


def _round(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else round(float(value), 4)


def curve_stats(iterations: np.ndarray, median: np.ndarray, smooth: int = SMOOTH_WINDOW) -> dict[str, Any]:
    """Numbers of one median curve (not yet smoothed): the first iteration where the smoothed median reaches each
    of `THRESHOLDS` (None: never), the final and the largest median, raw and smoothed."""
    iterations, median = np.asarray(iterations), np.asarray(median, float)
    smoothed = moving_average(median, smooth)
    empty = len(median) == 0
    return {
        "first_iteration": {f"{t:g}": first_reaching(iterations, smoothed, t) for t in THRESHOLDS},
        "final_median": None if empty else _round(median[-1]),
        "final_median_smoothed": None if empty else _round(smoothed[-1]),
        "max_median": None if empty else _round(median.max()),
        "max_median_smoothed": None if empty else _round(smoothed.max()),
    }


# ------------------------------------------------------------------------------------------------- runs

@dataclass(frozen=True)
class RunCurve:
    """What the summaries and curve plots need of one run directory."""

    run_dir: Path
    scene: str  # the scene's name (from the scene definition, so a .toml scene groups by its name)
    method: str
    seed: int
    planned_iterations: int  # config.iterations
    iterations: np.ndarray  # [n] int, the iterations in progress.csv
    test_success: np.ndarray  # [n]
    env_steps: np.ndarray  # [n]
    stop_iteration: int  # iteration at which the stop condition fired (goals_stopped), 0: never
    commit: str = NOT_RECORDED  # the code that made the run (`read_provenance`)
    machine: str = NOT_RECORDED  # the machine that made it
    preset: str = "paper"  # the recipe it started from (config.preset)


@dataclass
class CurveGroup:
    """The runs of one (scene, method) and their curve over the iterations all of them completed.

    `success` is [runs, iterations]; `median`, `q25`, `q75` are over runs and smoothed with a
    centred moving average over `smooth` iterations,
    `median_raw` is the median before smoothing.
    """

    scene: str
    method: str
    runs: list[RunCurve]
    smooth: int
    iterations: np.ndarray = field(init=False)
    success: np.ndarray = field(init=False)
    median_raw: np.ndarray = field(init=False)
    median: np.ndarray = field(init=False)
    q25: np.ndarray = field(init=False)
    q75: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        common = functools.reduce(np.intersect1d, [r.iterations for r in self.runs]) if self.runs else np.array([])
        self.iterations = np.asarray(common, int)
        rows = []
        for run in self.runs:
            position = {int(it): i for i, it in enumerate(run.iterations)}  # the last row of a repeated iteration
            rows.append(run.test_success[[position[int(it)] for it in self.iterations]])
        self.success = np.array(rows, float).reshape(len(self.runs), len(self.iterations))
        if len(self.iterations):
            q25, median, q75 = np.percentile(self.success, [25, 50, 75], axis=0)
        else:
            q25 = median = q75 = np.zeros(0)
        self.median_raw = median
        self.median, self.q25, self.q75 = (moving_average(v, self.smooth) for v in (median, q25, q75))

    @property
    def seeds(self) -> list[int]:
        return [r.seed for r in self.runs]

    @property
    def lengths(self) -> list[int]:
        """Iterations completed by each run."""
        return [len(r.iterations) for r in self.runs]

    @property
    def completed(self) -> int:
        """Iterations completed by every run of the group (the curve's length)."""
        return len(self.iterations)

    @property
    def truncated(self) -> bool:
        """Whether some run has iterations beyond the common ones (runs of different lengths)."""
        return any(n > self.completed for n in self.lengths)


def read_provenance(run_dir: str | Path) -> dict[str, str]:
    """{"commit", "machine"} of a run from its provenance.json, each `NOT_RECORDED` where the file (older runs) or
    the field is missing. A run that later processes resumed with other code or on another machine lists each
    after the first, with the iteration it trained from (``sessions``), e.g. "not recorded (iterations 1-28),
    fcae22c... (from iteration 29)" for a run begun before ghgg wrote the file.

    Raises:
        RunDirectoryError: the file is there but is not a JSON object.
    """
    path = Path(run_dir) / PROVENANCE_FILE
    if not path.is_file():
        return {"commit": NOT_RECORDED, "machine": NOT_RECORDED}
    try:
        recorded = json.loads(path.read_text())
    except ValueError as error:
        raise RunDirectoryError(f"{path}: not JSON ({error})") from None
    if not isinstance(recorded, dict):
        raise RunDirectoryError(f"{path}: expected a JSON object, found {type(recorded).__name__}")
    sessions = [s for s in recorded.get("sessions") or [] if isinstance(s, dict)]
    first_resumed = int(sessions[0].get("from_iteration") or 0) if sessions else 0
    if "commit" in recorded or "host" in recorded or "cpu" in recorded or not first_resumed:
        made = [(_commit_text(recorded), _machine_text(recorded))]
    else:  # begun by a ghgg that wrote no provenance.json
        made = [(f"{NOT_RECORDED} (iterations 1-{first_resumed})", f"{NOT_RECORDED} (iterations 1-{first_resumed})")]
    texts = {"commit": [made[0][0]], "machine": [made[0][1]]}
    last = made[0]
    for session in sessions:
        this = (_commit_text(session), _machine_text(session))
        since = f" (from iteration {int(session.get('from_iteration') or 0) + 1})"
        for i, key in enumerate(("commit", "machine")):
            if this[i] != last[i]:
                texts[key].append(this[i] + since)
        last = this
    return {key: ", ".join(values) for key, values in texts.items()}


def _commit_text(recorded: dict[str, Any]) -> str:
    commit = str(recorded.get("commit") or NOT_RECORDED)
    return commit + " + uncommitted changes" if commit != NOT_RECORDED and recorded.get("dirty") else commit


def _machine_text(recorded: dict[str, Any]) -> str:
    host, cpu = recorded.get("host"), recorded.get("cpu")
    return f"{host} ({cpu})" if host and cpu else str(host or cpu or NOT_RECORDED)


def load_run(run_dir: str | Path) -> RunCurve:
    """Read a run directory's config.json, progress.csv and provenance.json (see `ghgg.runs.rundir`,
    `read_provenance`)."""
    run_dir = Path(run_dir)
    config, scene = load_run_config(run_dir)
    progress = read_progress(run_dir)  # a missing or damaged file is an error naming it (and the line)
    iterations = np.asarray(progress.get("iteration", []), float).astype(int)
    stopped = progress.get("goals_stopped", np.zeros(0))
    return RunCurve(
        run_dir=run_dir, scene=scene.name, method=config.method.value, seed=int(config.seed),
        planned_iterations=int(config.iterations), iterations=iterations,
        test_success=np.asarray(progress.get("test_success", []), float),
        env_steps=np.asarray(progress.get("env_steps", []), float),
        stop_iteration=int(stopped[-1]) if len(stopped) and math.isfinite(stopped[-1]) else 0,
        preset=config.preset, **read_provenance(run_dir))


def find_runs(paths: Iterable[str | Path]) -> list[Path]:
    """Run directories: each path that holds a config.json, or else the folders below it that do (a sweep root,
    searched two levels deep). Duplicates are dropped; a path with no run in it is an error."""
    found: list[Path] = []
    for path in map(Path, paths):
        if (path / "config.json").is_file():
            runs = [path]
        else:
            runs = sorted({p.parent for pattern in ("*/config.json", "*/*/config.json") for p in path.glob(pattern)})
            if not runs:
                raise RunDirectoryError(f"{path} is not a ghgg run directory (no config.json) and holds none")
        found += [r for r in runs if r.resolve() not in {f.resolve() for f in found}]
    return found


def _order(key: tuple[str, str]) -> tuple:
    scene, setting = key
    method, preset = split_setting(setting)
    return (SCENE_ORDER.index(scene) if scene in SCENE_ORDER else len(SCENE_ORDER), scene,
            METHODS.index(method) if method in METHODS else len(METHODS), method, preset != "paper", preset)


def curve_groups(run_dirs: Iterable[str | Path], *, smooth: int = SMOOTH_WINDOW) -> dict[tuple[str, str], CurveGroup]:
    """The runs grouped by (scene, method's `setting_key`), in scene then method (ghgg, hgg, her) order, the paper
    recipe before the others, each group's runs in seed order, with their median curves (see `CurveGroup`)."""
    moving_average(np.zeros(1), smooth)  # check the window before reading anything
    grouped: dict[tuple[str, str], list[RunCurve]] = {}
    for run_dir in find_runs(run_dirs):
        run = load_run(run_dir)
        grouped.setdefault((run.scene, setting_key(run.method, run.preset)), []).append(run)
    return {key: CurveGroup(*key, sorted(grouped[key], key=lambda r: (r.seed, str(r.run_dir))), smooth)
            for key in sorted(grouped, key=_order)}


# ----------------------------------------------------------------------------------------------- paper

@functools.lru_cache(maxsize=1)
def paper_curves() -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """The paper's curves, {(scene, method): {"iteration", "env_steps", "runs", "median", "q25", "q75"}}, from the
    package's data/paper_curves.csv (4 scenes x ghgg/hgg/her; 400 iterations, 600 for FetchPickAndThrow)."""
    text = resources.files("ghgg").joinpath("data", "paper_curves.csv").read_text(encoding="utf-8")
    columns: dict[tuple[str, str], dict[str, list[float]]] = {}
    names = {"iteration": "iteration", "env_steps": "env_steps", "runs": "runs", "median": "success_median",
             "q25": "success_q25", "q75": "success_q75"}
    for row in csv.DictReader(io.StringIO(text)):
        target = columns.setdefault((row["scene"], row["method"]), {k: [] for k in names})
        for key, column in names.items():
            target[key].append(float(row[column]))
    curves = {}
    for key, values in columns.items():
        order = np.argsort(values["iteration"], kind="stable")
        curve = {k: np.asarray(v)[order] for k, v in values.items()}
        for k in ("iteration", "env_steps", "runs"):
            curve[k] = curve[k].astype(int)
        curves[key] = curve
    return curves


def paper_curve(scene: str, method: str) -> dict[str, np.ndarray] | None:
    """The paper's curve of one setting (see `paper_curves`), or None when the paper has none."""
    return paper_curves().get((scene, method))


def _paper_stats(scene: str, method: str, smooth: int, completed: int | None = None) -> dict[str, Any] | None:
    curve = paper_curve(scene, method)
    if curve is None:
        return None
    stats = {"runs": int(curve["runs"].max()), "iterations": int(curve["iteration"][-1]),
             **curve_stats(curve["iteration"], curve["median"], smooth),
             "first_iteration_unsmoothed": {f"{t:g}": first_reaching(curve["iteration"], curve["median"], t)
                                            for t in THRESHOLDS}}
    if completed is not None:
        # The paper's smoothed median at the iteration the runs have reached, to compare unfinished runs.
        hit = np.flatnonzero(curve["iteration"] == completed)
        stats["median_at_iterations_completed"] = (
            _round(moving_average(curve["median"], smooth)[hit[0]]) if len(hit) else None)
    return stats


def paper_summary(*, smooth: int = SMOOTH_WINDOW) -> dict[str, dict[str, dict[str, Any]]]:
    """The paper's numbers for every setting in paper_curves.csv, {scene: {method: stats}} (see `summarize`)."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for scene, method in sorted(paper_curves(), key=_order):
        out.setdefault(scene, {})[method] = _paper_stats(scene, method, smooth)
    return out


# --------------------------------------------------------------------------------------------- summary

def _smoothing(window: int) -> dict[str, Any]:
    if window == 1:
        return {"kind": "none", "window": 1, "description": "no smoothing"}
    return {"kind": "centred moving average", "window": window,
            "description": f"mean of the median over iterations i-{window // 2} .. i+{window // 2}, the window cut "
                           f"at the ends; the median is taken over seeds first"}


def summarize(run_dirs: Iterable[str | Path], *, smooth: int = SMOOTH_WINDOW) -> dict[str, Any]:
    """Per scene and method: the runs' numbers and the paper's, computed the same way.

    Returns::

        {"ghgg_version", "smoothing": {...}, "thresholds": [0.5, 0.8, 0.9],
         "made_by": {"commits": {commit: [run_dir, ...]}, "machines": {machine: [run_dir, ...]}},
         "scenes": {scene: {method: {         # method: "ghgg", or "ghgg+plus" for runs of --preset plus
             "preset",                                          # the recipe of the runs ("paper", "plus")
             "runs", "seeds", "run_dirs",                       # one entry per run, in seed order
             "commits", "machines",                             # per run, from provenance.json (or "not recorded")
             "iterations_completed",                            # iterations every run has (min over seeds)
             "iterations_per_seed", "iterations_planned",       # per run: progress.csv rows, config.iterations
             "first_iteration": {"0.5": int | None, ...},       # first iteration the smoothed median reaches it
             "final_median", "final_median_smoothed",           # at iteration iterations_completed
             "max_median", "max_median_smoothed",
             "stop_iteration",                                  # per run: goals_stopped, 0 = never fired
             "per_seed": [{"seed", "iterations", "first_iteration", "final_median", ...}],  # each run alone
             "paper": None | {"runs", "iterations", "first_iteration", "final_median", ...,
                              "first_iteration_unsmoothed", "median_at_iterations_completed"}}}}}

    The median over seeds is smoothed as described in the module docstring (`smooth` iterations, centred);
    "final" and "max" are given both raw and smoothed; success values are rounded to 4 decimals.
    """
    groups = curve_groups(run_dirs, smooth=smooth)
    scenes: dict[str, dict[str, Any]] = {}
    for (scene, method), group in groups.items():
        scenes.setdefault(scene, {})[method] = {
            "runs": len(group.runs),
            "seeds": group.seeds,
            "run_dirs": [str(r.run_dir) for r in group.runs],
            "commits": [r.commit for r in group.runs],
            "machines": [r.machine for r in group.runs],
            "iterations_completed": group.completed,
            "iterations_per_seed": group.lengths,
            "iterations_planned": [r.planned_iterations for r in group.runs],
            **curve_stats(group.iterations, group.median_raw, smooth),
            "stop_iteration": [r.stop_iteration for r in group.runs],
            "per_seed": [{"seed": r.seed, "iterations": len(r.iterations),
                          **curve_stats(r.iterations, r.test_success, smooth)} for r in group.runs],
            "preset": split_setting(method)[1],
            "paper": _paper_stats(scene, split_setting(method)[0], smooth, group.completed),
        }
    runs = [run for group in groups.values() for run in group.runs]
    made_by = {kind: {value: [str(r.run_dir) for r in runs if getattr(r, attribute) == value]
                      for value in sorted({getattr(r, attribute) for r in runs}, key=lambda v: (v == NOT_RECORDED, v))}
               for kind, attribute in (("commits", "commit"), ("machines", "machine"))}
    return {"ghgg_version": __version__, "smoothing": _smoothing(smooth), "thresholds": list(THRESHOLDS),
            "made_by": made_by, "scenes": scenes}


def paper_numbers(*, smooth: int = SMOOTH_WINDOW) -> dict[str, Any]:
    """The paper's numbers for all its settings, with the smoothing and thresholds used (``ghgg summary --paper``)."""
    return {"smoothing": _smoothing(smooth), "thresholds": list(THRESHOLDS), "paper": paper_summary(smooth=smooth)}


def write_summary(run_dirs: Iterable[str | Path], out_json: str | Path, *, smooth: int = SMOOTH_WINDOW
                  ) -> dict[str, Any]:
    """`summarize` the runs and write the result as JSON to `out_json`; returns it."""
    result = summarize(run_dirs, smooth=smooth)
    out_json = Path(out_json)
    out_json.parent.mkdir(parents=True, exist_ok=True)
    out_json.write_text(json.dumps(result, indent=2) + "\n")
    return result
