"""Reading model files (:mod:`gravitas_smt.csp.resolve`): encodings and included paths named as they are.

Regressions of the second user audit (docs/decisions/2026-12-17-user-audit-2.md): a UTF-16 model (as Windows
editors save it) was "unexpected character '�'"; ``#include "/etc"`` was "included file not found".
"""

from __future__ import annotations

import pytest

from gravitas_smt.csp import load_model
from gravitas_smt.errors import InputError

MODEL = 'var x = 0;\nP() = a -> Skip;\n#assert P() deadlockfree;\n'


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be", "utf-32"])
def test_a_utf16_model_is_named_not_utf8(tmp_path, encoding):
    f = tmp_path / "m.csp"
    f.write_bytes(MODEL.encode(encoding))
    with pytest.raises(InputError) as exc:
        load_model(f)
    assert str(f) in str(exc.value) and "not UTF-8" in str(exc.value) and "UTF-16" in str(exc.value)
    assert "save it as UTF-8" in str(exc.value)


def test_utf8_with_or_without_a_bom_still_loads(tmp_path):
    for data in (MODEL.encode(), MODEL.encode("utf-8-sig"), ("// é\n" + MODEL).encode()):
        f = tmp_path / "m.csp"
        f.write_bytes(data)
        assert load_model(f).assertions


def test_an_included_folder_is_named_a_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    for written in ("/etc", "sub"):
        f = tmp_path / "m.csp"
        f.write_text(f'#include "{written}";\n' + MODEL)
        with pytest.raises(InputError, match=f"included path is a folder, not a file: {written}"):
            load_model(f)
    f.write_text('#include "nope.csp";\n' + MODEL)
    with pytest.raises(InputError, match="included file not found: nope.csp"):
        load_model(f)


def test_an_included_utf16_file_is_named(tmp_path):
    (tmp_path / "lib.csp").write_bytes("var y = 1;\n".encode("utf-16"))
    f = tmp_path / "m.csp"
    f.write_text('#include "lib.csp";\n' + MODEL)
    with pytest.raises(InputError, match=r"lib\.csp: not UTF-8"):
        load_model(f)
