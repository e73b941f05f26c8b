"""`ghgg diagnose holds`: the README hold tables, from `ghgg diagnose pick`'s JSON lines."""

import json

from ghgg.cli import main


def row(iteration, held, pushed=None):
    ends = ({"untouched": 0.0, "pushed": pushed, "in_air": 0.0, "off_table": 1.0 - pushed} if pushed is not None
            else {"untouched": None, "pushed": None, "in_air": None, "off_table": None})
    return json.dumps({"iteration": iteration, "held": held, "failed_ends": ends})


def test_holds_are_averaged_per_bin_and_failed_ends_over_the_last_bin(tmp_path, capsys):
    path = tmp_path / "pick_diagnose_ghgg_s0.jsonl"
    # 1-10: 0.1 and 0.3 -> 20 %; 151-200: 0.8, 1.0 and 1.0 -> 93 %; the failed ends average 151 and 200 only,
    # since 199 had no failed episode.
    path.write_text("\n".join([row(1, 0.1), row(10, 0.3), row(151, 0.8, pushed=0.2), row(200, 1.0, pushed=0.6),
                               row(199, 1.0)]) + "\n")
    assert main(["diagnose", "holds", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| run | 1–10 | 11–20 |") and lines[0].endswith("| failed 151–200: off_table |")
    cells = [cell.strip() for cell in lines[2].strip("|").split("|")]
    assert cells[0] == "ghgg_s0"
    assert cells[1] == "20 %" and cells[2] == "–" and cells[10] == "93 %"
    assert cells[11:] == ["0 %", "40 %", "0 %", "60 %"]


def test_a_file_without_rows_is_refused_by_name(tmp_path, capsys):
    empty = tmp_path / "pick_diagnose_hgg_s0.jsonl"
    empty.write_text("\n")
    assert main(["diagnose", "holds", str(empty)]) == 2
    [line] = capsys.readouterr().err.splitlines()
    assert line.startswith("ghgg diagnose holds: error: ") and str(empty) in line


def test_a_file_of_other_json_is_refused_by_name(tmp_path, capsys):
    other = tmp_path / "summary.json"
    other.write_text('{"scenes": {}}\n')
    assert main(["diagnose", "holds", str(other)]) == 2
    assert f"{other} holds no rows of `ghgg diagnose pick`" in capsys.readouterr().err
