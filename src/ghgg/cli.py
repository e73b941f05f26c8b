"""The `ghgg` command line: train, eval, video, sweep, plot, summary, report, graph, scenes.

Everything a user runs is one of these sub-commands; the modules behind them keep only functions.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

from ghgg.envs.scenes import SCENES, SceneError

DEFAULT_THREADS = len(os.sched_getaffinity(0))  # the cores this process may use
OUT = Path("out")  # where a command writes when no --out says where: ignored by git, never a committed page


def _wrote(path: str | os.PathLike, note: str = "") -> None:
    """The one line every command prints for each file it writes (on stderr: stdout carries JSON and tables)."""
    print(f"wrote {path}{note}", file=sys.stderr)


def limit_threads(threads: int) -> None:
    """Run XLA on one thread when asked for one (MuJoCo's threads are the trainer's sim_threads).

    Must run before JAX starts its CPU backend, i.e. before the first array operation.
    """
    if threads < 1:
        raise ValueError(f"--threads: expected an integer >= 1, found {threads}")
    if threads == 1:
        os.environ["XLA_FLAGS"] = " ".join([os.environ.get("XLA_FLAGS", ""), "--xla_cpu_multi_thread_eigen=false"])


def _train(args: argparse.Namespace) -> int:
    from ghgg.envs.checks import load_scene
    from ghgg.runs.recorder import TrainingRun
    from ghgg.runs.rundir import run_name
    from ghgg.training.config import TrainConfig, apply_overrides

    limit_threads(args.threads)
    if args.resume:
        if (args.overrides or args.scene or args.method or args.seed is not None or args.rollout_batch
                or args.run_dir or args.preset != "paper"):
            raise ValueError("--resume continues a run with the configuration in its config.json; only "
                             "--iterations may be given with it")
        args.run_directory = Path(args.resume)  # what an interrupt's message offers to resume
        trainer = TrainingRun.resume(Path(args.resume), iterations=args.iterations, sim_threads=args.threads)
    else:
        config = TrainConfig()
        fields = {"preset": args.preset, "scene": args.scene, "method": args.method, "seed": args.seed,
                  "iterations": args.iterations, "rollout_batch": args.rollout_batch}
        overrides = [f"{k}={v}" for k, v in fields.items() if v is not None] + list(args.overrides)
        config = apply_overrides(config, overrides)
        if args.run_dir:
            run_dir = Path(args.run_dir)
        else:  # named after the scene (a .toml file's name field, not its file name), as the sweep names runs
            run_dir = Path("runs") / run_name(load_scene(config.scene).name, config.method.value, config.seed,
                                                other_fix=", or give --run-dir")
        if not run_dir.exists():  # what an interrupt's message offers to resume, once this command made it
            args.run_directory = run_dir
        trainer = TrainingRun.create(config, run_dir, sim_threads=args.threads)
        print(f"run directory: {run_dir}", file=sys.stderr)
    try:
        if trainer.iteration >= trainer.config.iterations:
            print(f"{trainer.run_dir} already finished its {trainer.config.iterations} iterations; extend it with "
                  f"--iterations N", file=sys.stderr)
            return 0
        rows = trainer.run(progress=not args.no_progress)
    finally:
        trainer.close()
    if rows:
        print(json.dumps({"run_dir": str(trainer.run_dir), "iteration": rows[-1]["iteration"],
                          "test_success": rows[-1]["test_success"]}))
    return 0


def _eval(args: argparse.Namespace) -> int:
    from ghgg.runs.loading import evaluate_run

    result = evaluate_run(Path(args.run_dir), episodes=args.episodes, which=args.checkpoint, seed=args.seed)
    print(json.dumps(result))
    return 0


def _video(args: argparse.Namespace) -> int:
    from ghgg.analysis import video  # imports no mujoco: MUJOCO_GL must be chosen first
    from ghgg.envs.checks import load_scene

    if bool(args.run_dir) == bool(args.scene or args.policy) or bool(args.scene) != bool(args.policy):
        raise ValueError("expected RUN_DIR, or --scene NAME with --policy scripted|random (and not both); found "
                         f"RUN_DIR={args.run_dir!r} --scene={args.scene!r} --policy={args.policy!r}")
    try:
        backend = video.select_gl()
        if args.run_dir:
            scene, policy, iteration = video.load_agent_policy(Path(args.run_dir), args.checkpoint)
            stem = f"{Path(args.run_dir).name}-{args.checkpoint}-it{iteration}"
        else:
            scene = load_scene(args.scene)
            policy = video.ScriptedPolicy(scene) if args.policy == "scripted" else video.RandomPolicy(args.seed)
            stem = f"{scene.name}-{args.policy}"
        out = Path(args.out or OUT / "videos" / f"{stem}-seed{args.seed}{'.mp4' if video.mp4_available() else '.gif'}")
        video.check_output(out)  # a bad name or a missing encoder fails before the rendering
        every = args.every or (2 if out.suffix.lower() == ".gif" else 1)
        recording = video.record(scene, policy, episodes=args.episodes, seed=args.seed, every=every, size=args.size,
                                 view=args.view)
        video.write_video(recording.frames, out, fps=video.FPS / every)
    except video.RenderError as error:
        print(f"ghgg video: error: {error}", file=sys.stderr)
        return 2
    _wrote(out)
    print(json.dumps({"out": str(out), "bytes": out.stat().st_size, "frames": len(recording.frames),
                      "episodes": args.episodes, "successes": recording.successes,
                      "success": sum(recording.successes) / args.episodes, "policy": policy.label, "gl": backend}))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from ghgg.runs.sweep import BackendMissing, print_plan_status, read_plan, run_grids, run_grids_ray

    if args.plan:
        grids = read_plan(Path(args.plan))
    else:
        grids = [{"scenes": args.scenes, "methods": args.methods, "seeds": args.seeds, "iterations": args.iterations,
                  "root": Path(args.root), "overrides": args.overrides}]
    if args.list:
        print_plan_status(grids, args.jobs)
        return 0
    if args.backend == "local":
        if args.address or args.cpus_per_run:
            raise ValueError("--address and --cpus-per-run are options of --backend ray; the local backend takes "
                             "--jobs")
        return run_grids(grids, jobs=args.jobs)
    if args.jobs != 1:
        raise ValueError(f"--jobs {args.jobs}: the ray backend runs as many runs at once as the cluster has CPUs "
                         "for; size each run with --cpus-per-run instead")
    try:
        return run_grids_ray(grids, address=args.address, cpus_per_run=args.cpus_per_run or 2,
                             max_retries=args.max_retries)
    except BackendMissing as error:
        print(f"ghgg sweep: error: {error}", file=sys.stderr)
        return 2


def _report(args: argparse.Namespace) -> int:
    from ghgg.analysis.report import write_report

    print(write_report(args.summaries, args.out, readme=args.readme))
    _wrote(args.out)
    if args.readme:
        _wrote(args.readme, " (its results table)")
    return 0


def _graph(args: argparse.Namespace) -> int:
    from ghgg.analysis.plots import describe_graph
    from ghgg.envs.checks import load_scene

    scene = load_scene(args.scene)
    out = Path(args.out or OUT / f"{scene.name}-graph.png")
    kwargs = {}
    if args.shape:
        kwargs["shape"] = tuple(int(v) for v in args.shape.lower().split("x"))
    if args.spacing:
        kwargs["spacing"] = args.spacing
    stats = describe_graph(scene, out, **kwargs)
    print(json.dumps(stats, indent=2, default=str))
    _wrote(out)
    return 0


def _plot_scene(args: argparse.Namespace) -> int:
    from ghgg.analysis import plots
    from ghgg.envs.checks import load_scene

    scenes = [load_scene(name) for name in args.scenes or sorted(SCENES)]
    written = plots.write_scene_pictures(scenes, Path(args.out), args.graph_dir)
    for path in written["scenes"].values():
        _wrote(path)
    for result in written["graphs"].values():
        _wrote(result["png"], f" (graph {result['graph_distance']:.3f} m, Euclidean "
                              f"{result['euclidean_distance']:.3f} m, {result['n_free']} / {result['n_lattice']} free)")
    return 0


def _plot_goals(args: argparse.Namespace) -> int:
    from ghgg.analysis import plots

    if args.out and len(args.run_dirs) > 1:
        raise ValueError(f"--out names the picture of one run; with several, each goes to "
                         f"{OUT / 'goals'}/<run>.png")
    names = [Path(run_dir).resolve().name for run_dir in args.run_dirs]
    if not args.out and (twice := sorted({name for name in names if names.count(name) > 1})):
        raise ValueError(f"runs named {', '.join(twice)} would share {OUT / 'goals'}/<run>.png; draw them one "
                         "at a time with --out")
    view = "" if args.view == "top" else f"_{args.view}"
    for run_dir, name in zip(args.run_dirs, names):
        out = Path(args.out) if args.out else OUT / "goals" / f"{name}{view}.png"
        plots.plot_goals(Path(run_dir), out, every=args.every, view=args.view)
        _wrote(out)
    return 0


def _plot_distance(args: argparse.Namespace) -> int:
    from ghgg.analysis import distances

    iterations = None
    if args.iterations:
        try:
            iterations = [int(v) for v in args.iterations.split(",")]
        except ValueError:
            raise ValueError(f"--iterations: expected iterations separated by commas (e.g. 10,50,100), found "
                             f"{args.iterations!r}") from None
    out = Path(args.out) if args.out else OUT / "distance" / f"{Path(args.run_dir).resolve().name}.png"
    result = distances.plot_distance(Path(args.run_dir), out, iterations=iterations, view=args.view)
    print(json.dumps({"iterations": result["iterations"], "agreement_with_graph": result["agreement"],
                      "straight_line_agreement_with_graph": result["straight_line_agreement"]}))
    _wrote(out)
    return 0


def _plot_curves(args: argparse.Namespace) -> int:
    from ghgg.analysis import plots

    out = Path(args.out)
    plots.plot_curves([Path(r) for r in args.run_dirs], out, paper=not args.no_paper, smooth=args.smooth)
    _wrote(out)
    return 0


def _summary(args: argparse.Namespace) -> int:
    from ghgg.analysis import summary

    if bool(args.run_dirs) == args.paper:
        raise ValueError("expected RUN_DIR... or --paper (not both)")
    result = (summary.paper_numbers(smooth=args.smooth) if args.paper
              else summary.summarize(args.run_dirs, smooth=args.smooth))
    text = json.dumps(result, indent=2)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
        _wrote(args.out)
    for kind, made in result.get("made_by", {}).items():  # the runs' code and machines at a glance
        counts = "; ".join(f"{value}: {len(runs)} run{'s' if len(runs) != 1 else ''}" for value, runs in made.items())
        print(f"{kind}: {counts}", file=sys.stderr)
    print(text)
    return 0


def _collect(args: argparse.Namespace) -> int:
    from ghgg.analysis.collect import collect_runs, unfinished_runs

    for path in collect_runs(args.runs, args.out, goals=args.goals):
        _wrote(path)
    for run_dir, done, planned in unfinished_runs(args.runs):
        print(f"note: {run_dir} has {done} of its {planned} iterations; collect it again when it has finished",
              file=sys.stderr)
    return 0


def _diagnose_paths(args: argparse.Namespace) -> int:
    from ghgg.analysis.diagnostics import labyrinth_episodes

    for row in labyrinth_episodes(args.run_dir, args.iterations):
        print(json.dumps(row))
    return 0


def _diagnose_pick(args: argparse.Namespace) -> int:
    from ghgg.analysis.diagnostics import pick_rows

    for row in pick_rows(args.run_dir, every=args.every):
        print(json.dumps(row), flush=True)
    return 0


def _diagnose_heights(args: argparse.Namespace) -> int:
    from ghgg.analysis.diagnostics import goal_height_blocks

    for row in goal_height_blocks(args.run_dir, every=args.every):
        print(json.dumps(row))
    return 0


def _diagnose_matching(args: argparse.Namespace) -> int:
    from ghgg.analysis.matching import compare_matching

    for row in compare_matching(args.run_dir, tasks=args.tasks, seed=args.seed):
        print(json.dumps(row), flush=True)
    return 0


def _diagnose_test(args: argparse.Namespace) -> int:
    from ghgg.analysis.diagnostics import test_policy_row

    print(json.dumps(test_policy_row(args.run_dir, episodes=args.episodes, which=args.checkpoint)))
    return 0


def _diagnose_holds(args: argparse.Namespace) -> int:
    from ghgg.analysis.diagnostics import hold_table

    print(hold_table(args.files))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from ghgg.analysis.compare import COMPARE_DPI, groups_figure, schedules_figure
    from ghgg.analysis.plots import save_figure

    if args.command == "compare groups":
        figure, rows = groups_figure([(label, run_dirs) for label, *run_dirs in args.group])
    else:
        figure, rows = schedules_figure(args.run_dirs)
    save_figure(figure, args.out, dpi=COMPARE_DPI)
    _wrote(args.out)
    print(json.dumps(rows, indent=1))
    return 0


def _scenes(args: argparse.Namespace) -> int:
    from ghgg.envs.checks import describe_scene, load_scene

    if args.targets:  # describe and check each; a bad one stops with its SceneError (one line, exit 2)
        for target in args.targets:
            print(f"{target}:\n{describe_scene(load_scene(target))}\n", flush=True)
        return 0
    for name, scene in SCENES.items():
        print(f"{name:22s} gripper={scene.gripper.value:8s} threshold={scene.distance_threshold:.2f} "
              f"steps={scene.max_episode_steps:3d} obstacles={len(scene.obstacles)} stop={scene.stop_fraction:g} "
              f"lattice={'x'.join(map(str, scene.graph_shape))}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ghgg", description="G-HGG, HGG and HER on MuJoCo Fetch scenes.")
    parser.add_argument("--debug", action="store_true",
                        help="on an error, show its traceback (also anywhere after the command, or GHGG_DEBUG=1)")
    commands = parser.add_subparsers(dest="command", required=True)
    for add_command in (_add_train, _add_eval, _add_video, _add_sweep, _add_plot, _add_summary, _add_report,
                        _add_graph, _add_scenes, _add_collect, _add_diagnose, _add_compare):
        add_command(commands)
    return parser


def _add_train(commands) -> None:
    from ghgg.core.curriculum import Method
    from ghgg.training.config import PRESETS, TrainConfig

    train = commands.add_parser("train", help="train an agent (new run or --resume)",
                                description="Train; every config field can be overridden as KEY=VALUE, "
                                            "e.g. agent.actor_lr=3e-4 curriculum.stop_fraction=0.6.")
    train.add_argument("--scene", help="built-in scene name or .toml file (default FetchPushLabyrinth)")
    train.add_argument("--method", choices=[m.value for m in Method], help=f"default {Method.GHGG.value}")
    train.add_argument("--iterations", type=int, help=f"default {TrainConfig.iterations}")
    train.add_argument("--preset", choices=sorted(PRESETS), default="paper",
                       help="the recipe to start from: paper (the authors' settings, the default) or plus (ghgg's "
                            "improved recipe, " + " ".join(PRESETS["plus"]) + ": HGG's and G-HGG's curriculum "
                            "never stops, HER is unchanged; chosen on the two pick scenes, its confirmation on all "
                            "four is under way: results/plus/README.md); "
                            "KEY=VALUE overrides apply after it, and preset=NAME among them applies that recipe "
                            "where it stands")
    train.add_argument("--seed", type=int)
    train.add_argument("--rollout-batch", type=int, help="episodes simulated together (default 50)")
    train.add_argument("--run-dir", help="default runs/<scene>-<method>-s<seed>")
    train.add_argument("--resume", metavar="RUN_DIR", help="continue a killed or finished run")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("--threads", type=int, default=DEFAULT_THREADS,
                       help=f"MuJoCo's simulation threads (default {DEFAULT_THREADS}, the cores this process may use); "
                            "1 also runs XLA on one thread, else XLA uses every core the process may use (limit "
                            "them with taskset). Results do not depend on it")
    train.add_argument("overrides", nargs="*", metavar="KEY=VALUE",
                       help="config overrides, anywhere among the options")
    train.set_defaults(func=_train)


def _add_eval(commands) -> None:
    from ghgg.training.rollout import EVAL_SEED

    evaluate = commands.add_parser("eval", help="success rate of a run's agent")
    evaluate.add_argument("run_dir")
    evaluate.add_argument("--episodes", type=int, default=100)
    evaluate.add_argument("--checkpoint", choices=["latest", "best"], default="latest")
    evaluate.add_argument("--seed", type=int, default=EVAL_SEED)
    evaluate.set_defaults(func=_eval)


def _add_video(commands) -> None:
    from ghgg.training.rollout import EVAL_SEED

    video = commands.add_parser("video", help="render test episodes of a policy offscreen to an MP4 or a GIF",
                                description="Render episodes of a run's agent, or of a scripted or random policy on "
                                            "a scene, offscreen (EGL, else OSMesa) to FILE.mp4 or FILE.gif.")
    video.add_argument("run_dir", nargs="?", help="a run directory (or give --scene and --policy)")
    video.add_argument("--checkpoint", choices=["latest", "best"], default="latest")
    video.add_argument("--scene", help="a scene to show --policy on, without a run")
    video.add_argument("--policy", choices=["scripted", "random"],
                       help="scripted: push the block (blocked gripper) or pick and place it (free gripper) in a "
                            "straight line; random: uniform actions")
    video.add_argument("--episodes", type=int, default=3)
    video.add_argument("--view", choices=["fetch", "top"], default="fetch",
                       help="fetch: Gymnasium's camera; top: from high above the table, the field as a map")
    video.add_argument("--seed", type=int, default=EVAL_SEED, help="draws the tasks (and random actions)")
    video.add_argument("--out", help=f"FILE.mp4 or FILE.gif (default {OUT / 'videos'}/<run>-<checkpoint>-it<N>-"
                                     "seed<K>.mp4, or <scene>-<policy>-seed<K>.mp4 with --scene; .gif where "
                                     "imageio-ffmpeg is not installed)")
    video.add_argument("--every", type=int, help="render every N-th step (default 1 for .mp4, 2 for .gif)")
    video.add_argument("--size", type=int, default=256, help="frame width in pixels (default 256)")
    video.set_defaults(func=_video)


def _add_sweep(commands) -> None:
    from ghgg.core.curriculum import Method

    methods = [m.value for m in Method]
    sweep = commands.add_parser("sweep", help="a grid of scenes × methods × seeds as local processes or Ray tasks")
    sweep.add_argument("--scenes", nargs="+", default=["FetchPushLabyrinth"])
    sweep.add_argument("--methods", nargs="+", default=methods[::-1], choices=methods)
    sweep.add_argument("--seeds", nargs="+", type=int, default=[0])
    sweep.add_argument("--iterations", type=int, default=400)
    sweep.add_argument("--root", default="runs", help="runs go to ROOT/<scene>-<method>-s<seed>")
    sweep.add_argument("--jobs", type=int, default=1,
                       help="runs at once, each pinned to its share of the cores (on 2 cores, --jobs 2 finishes "
                            "a pair of runs 1.2x sooner than one after the other)")
    sweep.add_argument("--backend", choices=["local", "ray"], default="local",
                       help="local: processes on this machine (--jobs); ray: one Ray task per run, on a local Ray "
                            "instance or the cluster at --address (pip install 'ghgg[ray]')")
    sweep.add_argument("--address", help="ray: the cluster to join, e.g. auto after `ray start` (default: start a "
                                         "local Ray instance)")
    sweep.add_argument("--cpus-per-run", type=int, help="ray: CPUs each run asks for and uses (default 2)")
    sweep.add_argument("--max-retries", type=int, default=3,
                       help="ray: times a run is started again, resuming, after its node died (default 3)")
    sweep.add_argument("--plan", help="a TOML file of [[grid]] tables run as one queue (instead of the grid "
                                      "options; see ghgg/sweep.py)")
    sweep.add_argument("--list", action="store_true",
                       help="start nothing: say where each run stands and what remains, with the hours it takes at "
                            "the seconds per iteration of the runs so far and --jobs at once")
    sweep.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    sweep.set_defaults(func=_sweep)


def _add_plot(commands) -> None:
    plot = commands.add_parser("plot", help="pictures: scene views, exploration goals, learning curves, learned distances",
                               description="Pictures; `ghgg plot WHAT --help` gives the options of each.")
    pictures = plot.add_subparsers(dest="picture", required=True, metavar="WHAT")
    _add_plot_scene(pictures)
    _add_plot_goals(pictures)
    _add_plot_curves(pictures)
    _add_plot_distance(pictures)


def _add_plot_scene(pictures) -> None:
    scene = pictures.add_parser("scene", help="top, front and side views of scenes",
                                description="Top, front and side views of each scene, one PNG per scene.")
    scene.add_argument("scenes", nargs="*", metavar="SCENE",
                       help="scene names or .toml files (default: every built-in scene)")
    scene.add_argument("--out", default=str(OUT / "scenes"), help=f"output directory (default {OUT / 'scenes'})")
    scene.add_argument("--graph-dir", help="also the obstacle-graph picture of each paper scene, into this "
                                           "directory (e.g. docs/graph)")
    scene.set_defaults(func=_plot_scene, command="plot scene")


def _add_plot_goals(pictures) -> None:
    goals = pictures.add_parser("goals", help="a run's exploration goals over the scene, by iteration",
                                description="A run's exploration goals over the scene, coloured by iteration.")
    goals.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run directories")
    goals.add_argument("--out", help=f"the PNG, for one run (default {OUT / 'goals'}/<run>.png, "
                                     "<run>_front.png or <run>_side.png)")
    goals.add_argument("--every", type=int, default=1, help="draw every N-th iteration (default 1: all)")
    goals.add_argument("--view", choices=["top", "front", "side"], default="top",
                       help="seen from above (x-y, default), the front (x-z) or the side (y-z, heights)")
    goals.set_defaults(func=_plot_goals, command="plot goals")


def _add_plot_distance(pictures) -> None:
    distance = pictures.add_parser(
        "distance", help="an LD-HGG run's learned distance over the scene at a few iterations, beside the graph's",
        description="The learned distance from the object start over a plane of the field through it (--view), at "
                    "some of the iterations the run saved it (every 10th and its last), beside G-HGG's graph "
                    "distance on one colour scale; prints each panel's rank correlation with the graph, and the "
                    "straight line's, the bar a learned distance must clear to show it has learned a wall (JSON).")
    distance.add_argument("run_dir", metavar="RUN_DIR", help="an LD-HGG run directory")
    distance.add_argument("--iterations", help="saved iterations to draw, e.g. 10,50,100 (default: 4 spread over "
                                               "the run, its last included)")
    distance.add_argument("--view", choices=("top", "side", "front"), default="top",
                          help="the plane through the object start: top (x-y at its height, the default), side "
                               "(y-z: over FetchPickObstacle's wall) or front (x-z)")
    distance.add_argument("--out", help=f"the PNG (default {OUT / 'distance'}/<run>.png)")
    distance.set_defaults(func=_plot_distance, command="plot distance")


def _add_plot_curves(pictures) -> None:
    from ghgg.analysis.summary import SMOOTH_WINDOW

    curves = pictures.add_parser("curves", help="learning curves: median and IQR per method, and the paper's",
                                 description="Test success against iteration per scene: median and 25-75 % band "
                                             "over seeds per method, beside the paper's.")
    curves.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run directories, or folders of runs")
    curves.add_argument("--out", default=str(OUT / "curves.png"), help=f"the PNG (default {OUT / 'curves.png'})")
    curves.add_argument("--smooth", type=int, help=f"centred moving-average window in iterations, odd "
                                                   f"(default {SMOOTH_WINDOW}; 1: none)")
    curves.add_argument("--no-paper", action="store_true", help="leave out the paper's curve")
    curves.set_defaults(func=_plot_curves, command="plot curves")


def _add_summary(commands) -> None:
    from ghgg.analysis.summary import SMOOTH_WINDOW

    summary = commands.add_parser("summary", help="runs grouped by scene and method against the paper (JSON)",
                                  description="Thresholds reached, final and best test success of runs grouped "
                                              "by scene and method, beside the paper's numbers, as JSON.")
    summary.add_argument("run_dirs", nargs="*", metavar="RUN_DIR", help="run directories (or folders of runs)")
    summary.add_argument("--out", help="also write the JSON to this file")
    summary.add_argument("--smooth", type=int, default=SMOOTH_WINDOW,
                         help=f"centred moving-average window in iterations, odd (default {SMOOTH_WINDOW}; 1: none)")
    summary.add_argument("--paper", action="store_true", help="only the paper's numbers, for all twelve settings")
    summary.set_defaults(func=_summary)


def _add_report(commands) -> None:
    report = commands.add_parser("report", help="the results page: every summary against the paper, judged")
    report.add_argument("summaries", nargs="+", metavar="SUMMARY_JSON", help="summary.json files of results folders")
    report.add_argument("--out", default=str(OUT / "results.md"),
                        help=f"the page (default {OUT / 'results.md'}; the committed one is results/README.md, "
                             "written only when --out names it)")
    report.add_argument("--readme", help="also put the table between the results markers of this file "
                                         "(README.md for the project's page)")
    report.set_defaults(func=_report)


def _add_graph(commands) -> None:
    graph = commands.add_parser("graph", help="obstacle graph statistics and picture")
    graph.add_argument("--scene", required=True)
    graph.add_argument("--shape", help="lattice n_x x n_y x n_z, e.g. 31x31x11 (default: the paper's grid)")
    graph.add_argument("--spacing", type=float, help="lattice spacing in metres instead of --shape")
    graph.add_argument("--out", help=f"PNG path (default {OUT}/<scene>-graph.png)")
    graph.set_defaults(func=_graph)


def _add_scenes(commands) -> None:
    scenes = commands.add_parser("scenes", help="list the built-in scenes, or describe and check scene files")
    scenes.add_argument("targets", nargs="*", metavar="SCENE",
                        help="scene names or .toml files: fields, obstacle graph, reachability, reach")
    scenes.set_defaults(func=_scenes)


def _add_collect(commands) -> None:
    collect = commands.add_parser(
        "collect", help="copy runs' small outputs into a results folder; its curves, summary and tables",
        description="Copy config.json, progress.csv and provenance.json of every run under RUNS to OUT/runs/<run>/, "
                    "then write OUT/curves.png and OUT/summary.json from every run there, and the diagnostic "
                    "tables (see ghgg.analysis.collect).")
    collect.add_argument("runs", nargs="+", metavar="RUNS", help="sweep roots or run directories")
    collect.add_argument("out", metavar="OUT", help="the results folder (the last path)")
    collect.add_argument("--goals", nargs="*", default=[], metavar="RUN",
                         help="run names whose exploration goals to draw (OUT/goals_<run>.png)")
    collect.set_defaults(func=_collect)


def _add_diagnose(commands) -> None:
    diagnose = commands.add_parser("diagnose", help="what a run's stored episodes and goals show (JSON lines)",
                                   description="Diagnostics of a run's replay and goals files; `ghgg diagnose WHAT "
                                               "--help` gives the options of each.")
    kinds = diagnose.add_subparsers(dest="diagnosis", required=True, metavar="WHAT")
    paths = kinds.add_parser("paths", help="FetchPushLabyrinth: block moves, raised episodes' energy, failed ends",
                             description="Per stored iteration of a FetchPushLabyrinth run: block moved, gripper "
                                         "height; the raised episodes' share of the EBP energy; where failed "
                                         "episodes left the block.")
    paths.add_argument("run_dir", metavar="RUN_DIR")
    paths.add_argument("--iterations", type=int, nargs=2, metavar=("FIRST", "LAST"),
                       help="only these stored iterations (default all)")
    paths.set_defaults(func=_diagnose_paths, command="diagnose paths")
    pick = kinds.add_parser("pick", help="a pick run: block touched, lifted, held; where failed episodes end",
                            description="Per stored iteration of a pick run: the share of exploration episodes in "
                                        "which the block was touched, lifted, held; where failed episodes left it.")
    pick.add_argument("run_dir", metavar="RUN_DIR")
    pick.add_argument("--every", type=int, default=1, help="every N-th stored iteration (default 1)")
    pick.set_defaults(func=_diagnose_pick, command="diagnose pick")
    heights = kinds.add_parser("heights", help="exploration goals' heights over blocks of iterations",
                               description="The exploration goals' heights pooled over blocks of iterations.")
    heights.add_argument("run_dir", metavar="RUN_DIR")
    heights.add_argument("--every", type=int, default=25, help="iterations per block (default 25)")
    heights.set_defaults(func=_diagnose_heights, command="diagnose heights")
    matching = kinds.add_parser("matching", help="the run's matching redone under each metric",
                                description="Which exploration goals HGG's and G-HGG's costs pick from the run's "
                                            "newest checkpoint's pool and critic (see ghgg.analysis.matching).")
    matching.add_argument("run_dir", metavar="RUN_DIR")
    matching.add_argument("--tasks", type=int, default=50, help="target tasks matched (default 50)")
    matching.add_argument("--seed", type=int, default=0)
    matching.set_defaults(func=_diagnose_matching, command="diagnose matching")
    test = kinds.add_parser("test", help="a pick run's test policy: block touched, lifted, held; where it fails",
                            description="What the run's deterministic test policy does with the block, on the test "
                                        "tasks of `ghgg eval`: the shares of the pick diagnosis (one JSON line).")
    test.add_argument("run_dir", metavar="RUN_DIR")
    test.add_argument("--episodes", type=int, default=100, help="test episodes (default 100)")
    test.add_argument("--checkpoint", choices=("latest", "best"), default="latest")
    test.set_defaults(func=_diagnose_test, command="diagnose test")
    holds = kinds.add_parser("holds", help="a README's hold table from `ghgg diagnose pick` files",
                             description="A Markdown table: per file (one run's `ghgg diagnose pick` lines) the "
                                         "held share per bin of iterations, and where failed episodes end.")
    holds.add_argument("files", nargs="+", metavar="FILE.jsonl")
    holds.set_defaults(func=_diagnose_holds, command="diagnose holds")


def _add_compare(commands) -> None:
    compare = commands.add_parser("compare", help="groups of runs, or rollout schedules, on one picture (JSON rows)",
                                  description="Runs of one scene on one picture, with their numbers as JSON; "
                                              "`ghgg compare WHAT --help` gives the options of each.")
    kinds = compare.add_subparsers(dest="comparison", required=True, metavar="WHAT")
    groups = kinds.add_parser("groups", help="groups of runs: median and band per group, and the paper's",
                              description="Each group's smoothed median over seeds and 25-75 % band, with the "
                                          "paper's for each method; then per group and per run the first "
                                          "iterations at 0.5 / 0.8 / 0.9 (JSON). The groups share one scene, each "
                                          "is of one method.")
    groups.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "RUN_DIR"),
                        help="a label and its run directories; repeat for each group (at most 4)")
    groups.add_argument("--out", default=str(OUT / "compare_groups.png"),
                        help=f"the PNG (default {OUT / 'compare_groups.png'})")
    groups.set_defaults(func=_compare, command="compare groups")
    schedules = kinds.add_parser("schedules", help="runs that differ in rollout_batch, each on its own",
                                 description="Each run's smoothed test success, coloured by its rollout_batch, with "
                                             "the paper's median.")
    schedules.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    schedules.add_argument("--out", default=str(OUT / "compare_schedules.png"),
                           help=f"the PNG (default {OUT / 'compare_schedules.png'})")
    schedules.set_defaults(func=_compare, command="compare schedules")


def main(argv: list[str] | None = None) -> int:
    """The `ghgg` command. Every error is one line on stderr and a non-zero exit status (2; 1 for an unexpected
    one); `--debug` anywhere on the command line, or GHGG_DEBUG=1, shows its traceback instead.

    SIGINT, SIGTERM and SIGHUP end every command with one line and the status 128 + the signal (130, 143, 129),
    at the first moment no run file is half-written (`ghgg.runs.interrupts`), with the resume hint only when a
    run directory exists to resume.
    """
    import signal

    from ghgg.runs.interrupts import INTERRUPT_SIGNALS, Interrupted, catching_interrupts  # before JAX's import

    as_process = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("GHGG_DEBUG", "") not in ("", "0")
    argv = [arg for arg in argv if arg != "--debug"]
    args = None
    with catching_interrupts():
        try:
            from ghgg.runs.checkpoint import CheckpointError, GhggWarning
            from ghgg.runs.rundir import RunDirectoryError
            from ghgg.training.loop import TrainingDiverged

            parser = build_parser()
            try:
                args, extra = parser.parse_known_args(argv)
            except SystemExit as exit_:  # --help, or a usage error already printed on one line
                return exit_.code if isinstance(exit_.code, int) else 0
            # KEY=VALUE overrides may stand anywhere among the options; argparse leaves those after an option over.
            if extra and hasattr(args, "overrides") and all("=" in arg and not arg.startswith("-") for arg in extra):
                args.overrides = list(args.overrides) + extra
            elif extra:
                print(f"ghgg {args.command}: error: unrecognized arguments: {' '.join(extra)} (see ghgg "
                      f"{args.command} --help)", file=sys.stderr)
                return 2
            expected = (SceneError, CheckpointError, RunDirectoryError, TrainingDiverged, ValueError, OSError,
                        ImportError)
            with warnings.catch_warnings():
                warnings.simplefilter("always", GhggWarning)  # ghgg's own warnings come once per event anyway
                show_other = warnings.showwarning

                def show(message, category, *rest, **options):  # ghgg's own on one line; JAX's and others' as is
                    if issubclass(category, GhggWarning):
                        print(f"ghgg {args.command}: warning: {_one_line(message)}", file=sys.stderr)
                    else:
                        show_other(message, category, *rest, **options)
                warnings.showwarning = show
                try:
                    return args.func(args)
                except Exception as error:
                    if debug:
                        raise
                    if isinstance(error, expected):
                        print(f"ghgg {args.command}: error: {_one_line(error)}", file=sys.stderr)
                        return 2
                    print(f"ghgg {args.command}: error: {type(error).__name__}: {_one_line(error)} (unexpected; "
                          f"GHGG_DEBUG=1 or --debug shows the traceback)", file=sys.stderr)
                    return 1
        except (Interrupted, KeyboardInterrupt) as interrupt:
            for signum in INTERRUPT_SIGNALS:  # the line below is the last word, whatever else arrives
                signal.signal(signum, signal.SIG_IGN)
            if debug:
                raise
            signum = interrupt.signum if isinstance(interrupt, Interrupted) else int(signal.SIGINT)
            command = args.command if args is not None else next((a for a in argv if not a.startswith("-")), "")
            run_dir = getattr(args, "run_directory", None)
            hint = (f"; resume with `ghgg train --resume {run_dir}`"
                    if run_dir is not None and (Path(run_dir) / "config.json").is_file() else "")
            print(f"ghgg{' ' + command if command else ''}: interrupted ({signal.Signals(signum).name}){hint}",
                  file=sys.stderr)
            status = 128 + signum
    if as_process:  # skip the interpreter's teardown, which can crash while XLA's threads still run
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


def _one_line(message: object) -> str:
    return " ".join(str(message).split())


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (the usage itself is in --help); sub-parsers inherit it."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


if __name__ == "__main__":
    sys.exit(main())
