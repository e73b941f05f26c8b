# Two entry points for a fresh machine: `make train` and `make test`.
# Both create the local virtual environment .venv on first use, with the exact versions of constraints.txt
# (known to work); `make constraints` rewrites that file from what .venv holds now.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
SCENE ?= FetchPushLabyrinth
METHOD ?= ghgg
ITERATIONS ?= 300
SEED ?= 0
PRESET ?= paper
RUN_DIR ?= runs/$(SCENE)-$(METHOD)-s$(SEED)
# The extras `make` installs, and whose dependencies constraints.txt pins (comma-separated, e.g. test,tensorboard).
EXTRAS ?= test
# Test processes of `make test` (pytest-xdist): most tests wait on the runs they start, so two share 2 cores well.
TEST_JOBS ?= 2

.PHONY: venv train test test-slow bench pages constraints clean

$(BIN)/ghgg: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[$(EXTRAS)]'
	touch $@

venv: $(BIN)/ghgg

train: venv
	$(BIN)/ghgg train --scene $(SCENE) --method $(METHOD) --iterations $(ITERATIONS) --seed $(SEED) --preset $(PRESET) \
		--run-dir $(RUN_DIR)

test: venv
	$(BIN)/python -m pytest -q -n $(TEST_JOBS)

test-slow: venv
	$(BIN)/python -m pytest -q -m slow

# The tables and pictures of the pages beyond the paper, from the runs collected under results/ (ghgg collect).
pages: venv
	for page in confirmation learned-distance ablations; do $(BIN)/python experiments/result_pages.py $$page --readme || exit 1; done

bench: venv
	$(BIN)/python benchmarks/sim_throughput.py
	$(BIN)/python benchmarks/graph.py
	$(BIN)/python benchmarks/iteration.py

# Pin every distribution that ghgg[$(EXTRAS)] needs (pyproject.toml's dependencies and those extras, and theirs in
# turn) at the version installed in .venv, e.g. after an upgrade there and a green `make test`. Rerun it after
# adding a dependency or an extra (then: make constraints EXTRAS=test,NEW, or add NEW to EXTRAS above).
constraints:
	$(BIN)/python -c "$$PIN_INSTALLED" $(EXTRAS) > constraints.txt.new
	mv constraints.txt.new constraints.txt

define PIN_INSTALLED
import platform, re, sys, tomllib
from importlib.metadata import distribution
from packaging.requirements import Requirement

extras = sys.argv[1].split(",")
project = tomllib.load(open("pyproject.toml", "rb"))["project"]
todo = [Requirement(r) for r in project["dependencies"]]
todo += [Requirement(r) for extra in extras for r in project["optional-dependencies"][extra]]
canonical = lambda name: re.sub(r"[-_.]+", "-", name).lower()
pins, seen = {}, set()
while todo:
    requirement = todo.pop()
    if (canonical(requirement.name), frozenset(requirement.extras)) in seen:
        continue
    seen.add((canonical(requirement.name), frozenset(requirement.extras)))
    dist = distribution(requirement.name)  # not installed: pip install -c constraints.txt -e '.[EXTRAS]' first
    pins[canonical(requirement.name)] = f"{dist.metadata['Name']}=={dist.version}"
    for sub in map(Requirement, dist.requires or []):
        if not sub.marker or any(sub.marker.evaluate({"extra": e}) for e in set(requirement.extras) | {""}):
            todo.append(sub)
print(f"# Versions known to work (Python {platform.python_version()}), installed by `make`:")
print("#   pip install -c constraints.txt -e '.[" + sys.argv[1] + "]'")
print("# Written by `make constraints` from .venv; pyproject.toml states only minimum versions.")
print("\n".join(pins[key] for key in sorted(pins)))
endef
export PIN_INSTALLED

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
