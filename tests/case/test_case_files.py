"""A case file that cannot be read as a case stops with one error naming the file and why."""

import logging
from pathlib import Path

import pytest

from fluidbed import Case, CaseError
from fluidbed.cli import main


def _refused(path, *words):
    with pytest.raises(CaseError) as err:
        Case.load(path)
    assert err.value.key == "case" and err.value.value == str(path)
    for word in words:
        assert word in str(err.value)
    return err.value


def test_non_utf8_bytes_name_the_offset(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "b\xe9d"\n'.encode("latin-1"))
    _refused(path, "not UTF-8", "offset 9", "0xe9")


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n   # and another\n"])
def test_an_empty_case_file_is_refused(tmp_path, text):
    path = tmp_path / "empty.toml"
    path.write_text(text)
    _refused(path, "holds no keys")


def test_a_directory_is_not_a_case(tmp_path):
    _refused(tmp_path, "is a directory")


def test_an_unreadable_file_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "locked.toml"
    path.write_text('name = "x"\n')

    def denied(self):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", denied)
    _refused(path, "cannot be read", "Permission denied")


def test_invalid_toml_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[domain\nlength = 1")
    _refused(path, "not valid TOML", "line 1")


def test_the_cli_prints_one_line_and_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(logging.getLogger("fluidbed"), "handlers", [])  # the CLI adds its own
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"name = '\xff'\n")
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not UTF-8" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()
