"""``gravitas check MODEL.csp --engine maxsat``: the optimum as smt answers it, JSON, limits, and exit 2 with the
reason for a model outside the fragment."""

from __future__ import annotations

import json

from gravitas_smt.gtn import to_csp
from tests.conftest import EXAMPLES
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call


def test_the_pipeline_csp_optimum_as_json(capsys, tmp_path):
    path = tmp_path / "pipeline.csp"
    path.write_text(to_csp(family.pipeline(2, 3)))
    code, out, _ = run(capsys, "check", str(path), "--engine", "maxsat", "--timeout", "60", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["verdict"] == "VALID" and d["value"] == oracle(family.instance(2, 3))[0]
    assert d["reason"] is None and d["stats"]["engine"] == "maxsat" and d["stats"]["bound"] == d["stats"]["horizon"]
    assert "recover" in d["witness"]


def test_text_names_the_bound_and_the_optimum(capsys):
    code, out, _ = run(capsys, "check", str(EXAMPLES / "csp" / "coins.csp"), "--engine", "maxsat", "--assert", "1")
    assert code == 0 and "the optimal value 2" in out and "Complete Bound:" in out


def test_a_model_outside_the_fragment_is_exit_2_with_its_reason(capsys):
    path = str(EXAMPLES / "csp" / "auv_energy.csp")
    code, out, err = run(capsys, "check", path, "--engine", "maxsat", "--assert", "1")
    assert code == 2 and "maxsat does not apply" in err and "Λ is not a sum of per-execution terms" in err


def test_max_horizon_below_the_bound_is_a_bounded_answer_and_a_bad_one_is_refused(capsys):
    coins = str(EXAMPLES / "csp" / "coins.csp")
    code, out, _ = run(capsys, "check", coins, "--engine", "maxsat", "--assert", "2", "--max-horizon", "3")
    assert code == 0 and "within 3 block steps" in out
    code, _, err = run(capsys, "check", coins, "--engine", "maxsat", "--max-horizon", "-1")
    assert code == 2 and "--max-horizon" in err


def test_other_assertion_kinds_are_refused_and_the_rest_checked(capsys):
    code, _, err = run(capsys, "check", str(EXAMPLES / "csp" / "dining.csp"), "--engine", "maxsat", "--assert", "1")
    assert code == 2 and "the maxsat engine answers reaches assertions" in err
