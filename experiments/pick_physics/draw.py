"""Pictures of the scripted pick-and-place (ghgg.envs.scripted.PickAndPlace) on the three pick scenes, seed 0:
the block's and the gripper's paths over the scene's top, front and side views, and scripted.json with every
seed's outcome. On FetchPickAndThrow, whose MuJoCo 2.x gripper weld keeps the arm short of the bins, it throws into
the near row (the goals cycling over it), and with this MuJoCo's weld it carries the block into all eight bins
(FetchPickAndThrow_mujoco3_weld). The same controller is the CI test tests/test_pick_physics.py.

    .venv/bin/python experiments/pick_physics/draw.py [--seeds 10] [--out results/pick_physics]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ghgg.analysis.plots import draw_path, save_figure, scene_figure
from ghgg.envs.scenes import SCENES, GripperWeld, Scene
from ghgg.envs.scripted import PickAndPlace
from ghgg.envs.sim import FetchBatch

RESULTS = Path(__file__).resolve().parents[2] / "results" / "pick_physics"
SEEDS = 10


def run(scene: Scene, seeds: list[int], goals: np.ndarray | None = None
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(block path [T+1, N, 3], gripper path [T+1, N, 3], goals [N, 3], success [N]) of the seeds."""
    batch = FetchBatch(scene, len(seeds))
    obs = batch.reset(seed=seeds, goals=goals)
    controller = PickAndPlace(scene, len(seeds))
    block, grip = [obs["achieved_goal"]], [obs["observation"][:, :3]]
    for _ in range(scene.max_episode_steps):
        result = batch.step(controller(obs["observation"], obs["desired_goal"]))
        obs = result.observation
        block.append(obs["achieved_goal"])
        grip.append(obs["observation"][:, :3])
    return np.array(block), np.array(grip), obs["desired_goal"], result.success


def near_bins_throw(n: int) -> tuple[Scene, np.ndarray]:
    """FetchPickAndThrow (MuJoCo 2.x's weld), and `n` goals cycling over its near row of bins."""
    scene = SCENES["FetchPickAndThrow"]
    points = np.asarray(scene.goal.points)
    near = points[points[:, 0] < 1.7]
    return scene, near[np.arange(n) % len(near)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=SEEDS, help=f"seeds 0..N-1 per scene (default {SEEDS})")
    parser.add_argument("--out", type=Path, default=RESULTS, help="the folder of the pictures and scripted.json")
    args = parser.parse_args()
    seeds = list(range(args.seeds))
    summary = {}
    cases = [(name, SCENES[name], None, "scripted pick-and-place", "placed")
             for name in ("FetchPickNoObstacle", "FetchPickObstacle")]
    cases.append(("FetchPickAndThrow", *near_bins_throw(len(seeds)), "scripted throw", "thrown in"))
    mujoco3_weld = SCENES["FetchPickAndThrow"].replace(gripper_weld=GripperWeld.MUJOCO3)
    cases.append(("FetchPickAndThrow_mujoco3_weld", mujoco3_weld, None, "scripted pick-and-place, this MuJoCo's weld",
                  "placed"))
    for name, scene, goals, what, done in cases:
        block, grip, goals, success = run(scene, seeds, goals)
        distance = np.linalg.norm(block[-1] - goals, axis=1)
        summary[name] = {"seeds": seeds, "success": success.astype(int).tolist(),
                         "final_distance_m": distance.round(4).tolist(),
                         "block_max_lift_m": (block[..., 2].max(axis=0) - block[0, :, 2]).round(3).tolist()}
        figure, axes, handles = scene_figure(scene, title=f"{scene.name}: {what}, seed 0 "
                                                          f"({done if success[0] else 'missed'}; "
                                                          f"{success.sum()}/{len(seeds)} seeds {done})")
        for view in ("top", "front", "side"):
            handles_view = draw_path(axes[view], grip[:, 0], view=view, color="#555555", label="gripper",
                                     linewidth=1.2, linestyle=(0, (3, 2)))
            handles_view += draw_path(axes[view], block[:, 0], view=view, color="#1f77b4", label="block")
            axes[view].scatter(*goals[0, [{"top": 0, "front": 0, "side": 1}[view],
                                          {"top": 1, "front": 2, "side": 2}[view]]],
                               marker="x", color="black", s=40, zorder=9)
        axes["legend"].legend(handles=handles + handles_view, loc="upper left", fontsize=7.5, frameon=False)
        out = save_figure(figure, args.out / f"{name}.png")
        print(f"wrote {out} ({success.sum()}/{len(seeds)})")
    (args.out / "scripted.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {args.out / 'scripted.json'}")


if __name__ == "__main__":
    main()
