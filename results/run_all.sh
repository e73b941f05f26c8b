#!/usr/bin/env bash
# The training runs behind results/: safe to re-run, finished runs are skipped and unfinished ones resumed.
#   nohup bash results/run_all.sh > runs/run_all.log 2>&1 &
# Runs live in ./runs (ignored by git); make it a link to a folder outside the work tree, e.g.
# `ln -s /root/ghgg-runs runs`, so that checkpoints outlive a fresh checkout and a later session resumes them.
set -euo pipefail
cd "$(dirname "$0")/.."
GHGG=${GHGG:-.venv/bin/ghgg}
mkdir -p runs/
# HER on the standard FetchPush task, 2 seeds.
$GHGG sweep --scenes FetchPush --methods her --seeds 0 1 --iterations 80 --root runs/fetchpush_her
# FetchPushLabyrinth, 300 iterations: G-HGG 3 seeds, HGG and HER 2 seeds.
$GHGG sweep --scenes FetchPushLabyrinth --methods ghgg --seeds 0 --iterations 300 --root runs/labyrinth
$GHGG sweep --scenes FetchPushLabyrinth --methods hgg her --seeds 0 --iterations 300 --root runs/labyrinth
$GHGG sweep --scenes FetchPushLabyrinth --methods ghgg --seeds 1 2 --iterations 300 --root runs/labyrinth
$GHGG sweep --scenes FetchPushLabyrinth --methods hgg her --seeds 1 --iterations 300 --root runs/labyrinth
# An experiment beside the grid: G-HGG with the authors' interleaved schedule (20 updates after each episode).
$GHGG sweep --scenes FetchPushLabyrinth --methods ghgg --seeds 0 --iterations 300 --root runs/labyrinth_rollout1 rollout_batch=1
