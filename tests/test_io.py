"""``read_json``: every JSON input within documented limits, a clear MissionError otherwise."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES

from gravitas_smt.cli import main
from gravitas_smt.errors import MissionError
from gravitas_smt.io import MAX_JSON_DEPTH, parse_json, read_json
from gravitas_smt.mission import load_mission
from gravitas_smt.sim.world import load_world

CASE = EXAMPLES / "missions" / "case-study.json"


def mission_text(**changes) -> dict:
    m = json.loads(CASE.read_text())
    m.update(changes)
    return m


@pytest.mark.parametrize("loader", [read_json, load_mission, load_world])
def test_deeply_nested_json_is_refused_before_decoding(tmp_path, loader):
    f = tmp_path / "deep.json"
    f.write_text("[" * 100_000 + "]" * 100_000)  # RecursionError inside json.loads otherwise
    with pytest.raises(MissionError) as err:
        loader(f)
    assert err.value.field == "<file>" and f"deeper than {MAX_JSON_DEPTH}" in err.value.problem


def test_nesting_at_the_limit_is_read():
    deep = "[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH
    assert parse_json(deep) is not None
    with pytest.raises(MissionError):
        parse_json("[" + deep + "]")
    assert parse_json('["[[[[", {"a": "}}}"}]') == ["[[[[", {"a": "}}}"}]  # brackets in strings


def test_a_byte_order_mark_is_accepted_in_missions_as_in_models(tmp_path):
    f = tmp_path / "bom.json"
    f.write_bytes(b"\xef\xbb\xbf" + CASE.read_bytes())
    assert load_mission(f).name == "case-study"


@pytest.mark.parametrize(
    ("raw", "problem"),
    [
        (b"\xff\xfe{}", "not UTF-8"),
        (b'{"a": ' + b"1" * 5000 + b"}", "not usable JSON"),  # past Python's int-string limit
        (b'{"a": ', "not JSON"),
    ],
)
def test_undecodable_files_are_mission_errors(tmp_path, raw, problem):
    f = tmp_path / "bad.json"
    f.write_bytes(raw)
    with pytest.raises(MissionError) as err:
        load_mission(f)
    assert problem in err.value.problem


def test_folders_and_missing_files(tmp_path):
    for p, what in [(tmp_path, "a folder"), (tmp_path / "none.json", "no such file")]:
        with pytest.raises(MissionError) as err:
            read_json(p)
        assert what in err.value.problem


def test_oversized_file_is_refused_without_reading(tmp_path, monkeypatch):
    import gravitas_smt.io as io

    monkeypatch.setattr(io, "MAX_JSON_BYTES", 100)
    f = tmp_path / "big.json"
    f.write_text(json.dumps(mission_text()))
    with pytest.raises(MissionError) as err:
        io.read_json(f)
    assert "over the limit of 100" in err.value.problem


@pytest.mark.parametrize(
    ("field", "change"),
    [
        ("r_energy", {"r_energy": 10**400}),  # OverflowError in float() otherwise
        ("e_energy", {"e_energy": 1e13}),
        ("energy", {"energy": 10**30}),
        ("start", {"start": [10**20, 0]}),
    ],
)
def test_numbers_beyond_the_documented_magnitude_name_their_field(tmp_path, field, change):
    f = tmp_path / "m.json"
    f.write_text(json.dumps(mission_text(**change)))
    with pytest.raises(MissionError) as err:
        load_mission(f)
    assert err.value.field == field and "at most 10^12" in err.value.problem


def test_huge_reward_is_refused_at_its_field(tmp_path):
    m = mission_text()
    m["areas"][0]["reward"] = 10**30  # reached the smt engine's warm start before
    f = tmp_path / "m.json"
    f.write_text(json.dumps(m))
    with pytest.raises(MissionError) as err:
        load_mission(f)
    assert err.value.field == "areas[0].reward"


def test_cli_validate_a_deep_plan_file(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text("{" * 5000 + "}" * 5000)
    code = main(["validate", str(CASE), str(plan), "--level", "2"])
    err = capsys.readouterr().err
    assert code == 2 and "plan.json" in err and "nested deeper" in err and "Traceback" not in err


def test_atomic_write_refuses_a_folder_and_writes_through_a_link(tmp_path):
    """Audit 2: ``view RUN --out LINK`` replaced a link to a folder with the page ("written: examples")."""
    import pytest

    from gravitas_smt.io import atomic_write

    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "keep.txt").write_text("kept")
    link = tmp_path / "link"
    link.symlink_to(folder)
    for where in (folder, link):
        with pytest.raises(IsADirectoryError, match="a folder, not a file") as info:
            atomic_write(where, "page")
        assert info.value.filename == str(where)
    assert link.is_symlink() and (folder / "keep.txt").read_text() == "kept"
    real = tmp_path / "real.html"
    real.write_text("old")
    to_file = tmp_path / "to_file.html"
    to_file.symlink_to(real)
    atomic_write(to_file, "new")
    assert to_file.is_symlink() and real.read_text() == "new"


def test_atomic_write_failure_names_the_path_asked_for(tmp_path):
    """Audit 2: an --out under a file named the temporary file (``.x.html.zvfz5v9x.tmp``)."""
    import pytest

    from gravitas_smt.io import atomic_write

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    where = blocker / "x.html"
    with pytest.raises(OSError) as info:
        atomic_write(where, "page")
    assert info.value.filename == str(where) and ".tmp" not in str(info.value)
    assert f"{blocker} is a file, not a folder" in str(info.value)
    assert list(tmp_path.iterdir()) == [blocker]
