"""results/hold_table.py: the README hold tables, from pick_diagnose.py's JSON lines."""

import json
import subprocess
import sys
from pathlib import Path

HOLD_TABLE = Path(__file__).resolve().parent.parent / "results" / "hold_table.py"


def run(*paths):
    return subprocess.run([sys.executable, str(HOLD_TABLE), *map(str, paths)], capture_output=True, text=True)


def row(iteration, held, pushed=None):
    ends = ({"untouched": 0.0, "pushed": pushed, "in_air": 0.0, "off_table": 1.0 - pushed} if pushed is not None
            else {"untouched": None, "pushed": None, "in_air": None, "off_table": None})
    return json.dumps({"iteration": iteration, "held": held, "failed_ends": ends})


def test_holds_are_averaged_per_bin_and_failed_ends_over_the_last_bin(tmp_path):
    path = tmp_path / "pick_diagnose_ghgg_s0.jsonl"
    # 1-10: 0.1 and 0.3 -> 20 %; 151-200: 0.8, 1.0 and 1.0 -> 93 %; the failed ends average 151 and 200 only,
    # since 199 had no failed episode.
    path.write_text("\n".join([row(1, 0.1), row(10, 0.3), row(151, 0.8, pushed=0.2), row(200, 1.0, pushed=0.6),
                               row(199, 1.0)]) + "\n")
    done = run(path)
    assert done.returncode == 0, done.stderr
    cells = [cell.strip() for cell in done.stdout.splitlines()[2].strip("|").split("|")]
    assert cells[0] == "ghgg_s0"
    assert cells[1] == "20 %" and cells[2] == "–" and cells[10] == "93 %"
    assert cells[11:] == ["0 %", "40 %", "0 %", "60 %"]


def test_a_file_without_rows_is_refused_by_name(tmp_path):
    empty = tmp_path / "pick_diagnose_hgg_s0.jsonl"
    empty.write_text("\n")
    done = run(empty)
    assert done.returncode != 0 and str(empty) in done.stderr
