#!/usr/bin/env bash
# The training runs behind results/, as one queue (results/plan.toml): safe to re-run, finished runs are
# skipped and unfinished ones resumed.
#   nohup bash results/run_all.sh > runs/run_all.log 2>&1 &
# Two runs side by side, each pinned to one core, finish a pair 1.2x sooner than one after the other on this
# 2-core machine (benchmarks/parallel_runs.py), hence --jobs 2.
# Runs live in ./runs (ignored by git); make it a link to a folder outside the work tree, e.g.
# `ln -s /root/ghgg-runs runs`, so that checkpoints outlive a fresh checkout and a later session resumes them.
set -euo pipefail
cd "$(dirname "$0")/.."
GHGG=${GHGG:-.venv/bin/ghgg}
mkdir -p runs/
$GHGG sweep --plan results/plan.toml --jobs "${JOBS:-2}"
