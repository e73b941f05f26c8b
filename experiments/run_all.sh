#!/usr/bin/env bash
# The training runs behind results/, as one queue (results/plan.toml): safe to re-run, finished runs are
# skipped and unfinished ones resumed.
#   nohup bash experiments/run_all.sh > runs/run_all.log 2>&1 &
# Two runs side by side, each pinned to one core, finish a pair 1.2x sooner than one after the other on this
# 2-core machine (benchmarks/parallel_runs.py), hence --jobs 2.
# The queue runs the committed code (HEAD, copied to runs/queue-src/), not the working tree: a run that starts
# while the sources are being edited must not import half an edit.
# Runs live in ./runs (ignored by git); make it a link to a folder outside the work tree, e.g.
# `ln -s /root/ghgg-runs runs`, so that checkpoints outlive a fresh checkout and a later session resumes them.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv/bin/python}
mkdir -p runs/
rm -rf runs/queue-src && mkdir runs/queue-src
git archive HEAD src results/plan.toml | tar -x -C runs/queue-src
echo "queue code: $(git rev-parse --short HEAD)"
GHGG_SOURCE_COMMIT="$(git rev-parse HEAD)" PYTHONPATH="$PWD/runs/queue-src/src" $PYTHON -m ghgg.cli sweep --plan runs/queue-src/results/plan.toml --jobs "${JOBS:-2}"
