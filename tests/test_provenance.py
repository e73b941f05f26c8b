"""How `ghgg summary` names what made a run from its provenance.json, when processes with other code resumed it."""

import json

from ghgg.analysis.summary import NOT_RECORDED, read_provenance

MACHINE = {"host": "vm", "cpu": "AMD EPYC [avx2]"}


def session(commit, from_iteration, dirty=False, **machine):
    return {"commit": commit, "dirty": dirty, "from_iteration": from_iteration, **(machine or MACHINE)}


def write(tmp_path, recorded) -> str:
    (tmp_path / "provenance.json").write_text(json.dumps(recorded))
    return read_provenance(tmp_path)


def test_a_run_made_and_resumed_by_one_commit_names_it_once(tmp_path):
    made = {"commit": "aaa", "dirty": False, **MACHINE, "sessions": [session("aaa", 0), session("aaa", 40)]}
    assert write(tmp_path, made) == {"commit": "aaa", "machine": "vm (AMD EPYC [avx2])"}


def test_a_resume_by_other_code_or_on_another_machine_is_listed_from_its_iteration(tmp_path):
    made = {"commit": "aaa", "dirty": False, **MACHINE,
            "sessions": [session("aaa", 0), session("bbb", 40, dirty=True), session("bbb", 60, dirty=True, host="node-2",
                                                                                      cpu="Xeon [avx512f]")]}
    assert write(tmp_path, made) == {
        "commit": "aaa, bbb + uncommitted changes (from iteration 41)",
        "machine": "vm (AMD EPYC [avx2]), node-2 (Xeon [avx512f]) (from iteration 61)"}


def test_a_run_begun_before_provenance_was_written_says_which_iterations_are_unknown(tmp_path):
    made = {"sessions": [session("ccc", 28), session("ddd", 66)]}
    assert write(tmp_path, made) == {
        "commit": f"{NOT_RECORDED} (iterations 1-28), ccc (from iteration 29), ddd (from iteration 67)",
        "machine": f"{NOT_RECORDED} (iterations 1-28), vm (AMD EPYC [avx2]) (from iteration 29)"}
