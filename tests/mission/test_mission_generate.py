"""``gravitas mission generate``: at most :data:`~gravitas_smt.mission.generate.MAX_AREAS` areas.

Regression of the second user audit (docs/decisions/2026-12-17-user-audit-2.md): ``--areas 100000`` wrote an 18 MB
mission no engine can plan.
"""

from __future__ import annotations

import pytest

from gravitas_smt.cli import main
from gravitas_smt.errors import OptionError
from gravitas_smt.mission.generate import MAX_AREAS, generate_mission


def test_the_generator_refuses_more_than_its_maximum():
    assert len(generate_mission(MAX_AREAS, seed=1).areas) == MAX_AREAS
    with pytest.raises(OptionError, match=f"the number of areas must be at most {MAX_AREAS}, got {MAX_AREAS + 1}"):
        generate_mission(MAX_AREAS + 1, seed=1)


@pytest.mark.parametrize("areas", ["100000", str(MAX_AREAS + 1), "0", "-3"])
def test_cli_areas_out_of_range_is_exit_2_and_writes_nothing(capsys, tmp_path, areas):
    out = tmp_path / "m.json"
    code = main(["mission", "generate", "--areas", areas, "--seed", "1", "--out", str(out)])
    o, err = capsys.readouterr()
    assert code == 2 and o == "" and not out.exists() and "Traceback" not in err
    expected = "at least 1" if int(areas) < 1 else f"at most {MAX_AREAS}"
    assert f"--areas must be {expected}, got {int(areas)}" in err
