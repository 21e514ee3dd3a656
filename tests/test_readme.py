"""The README's snippets are tests: a newcomer who follows it top to bottom hits no error and
no silent empty result.

Every ```python block runs, in order, in one namespace, in a fresh folder (the first one makes
the scene the others read), and each must print something. Every ``granvid`` line of the
"Command line" block runs through the CLI in the same folder, in order, and must exit 0; the
lines on ``../shared/data`` run when the real sequences are there (linked in, never copied).
"""

import contextlib
import io
import os
import re
import shlex
from pathlib import Path

import pytest

from granvid.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DATA = ROOT.parent / "shared" / "data"


def _blocks(lang: str, after: str = "") -> list[str]:
    text = README[README.index(after) :] if after else README
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.slow
def test_the_python_snippets_run_and_show_something(in_tmp):
    blocks = _blocks("python")
    assert len(blocks) >= 3
    namespace: dict = {}
    for k, code in enumerate(blocks, 1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"README.md python block {k}", "exec"), namespace)  # noqa: S102
        assert out.getvalue().strip(), f"README python block {k} prints nothing:\n{code}"
    # the ch. 7 block finds the scene's labelled events, not nothing
    assert "new" in out.getvalue() or "update" in out.getvalue()


def _commands() -> list[list[str]]:
    block = _blocks("sh", after="## Command line")[0]
    lines = block.replace("\\\n", " ").splitlines()
    cmds = []
    for line in lines:
        line = line.split("  #")[0].strip()
        if line.startswith("granvid "):
            cmds.append(shlex.split(line)[1:])
    return cmds


def _run_lines(cmds, capsys) -> None:
    for argv in cmds:
        rc = main(argv)
        err = capsys.readouterr().err
        assert rc == 0, f"granvid {' '.join(argv)} -> {rc}: {err}"
        assert "Traceback" not in err


@pytest.mark.slow
def test_the_command_line_examples_run_in_order(in_tmp, capsys):
    """Every line on files the README's own first line makes."""
    cmds = [a for a in _commands() if not any("shared/data" in x for x in a)]
    assert len(cmds) >= 12
    _run_lines(cmds, capsys)
    assert (in_tmp / "out" / "a" / "report.html").is_file()


@pytest.mark.slow
@pytest.mark.skipif(not DATA.is_dir(), reason=f"the real sequences are not in {DATA}")
def test_the_real_data_command_lines_run(in_tmp, capsys):
    """The lines on ../shared/data, with the real sequences linked where the README expects
    them (never copied), each on a stretch of its frames to stay quick."""
    (in_tmp.parent / "shared").mkdir(exist_ok=True)
    link = in_tmp.parent / "shared" / "data"
    if not link.exists():
        os.symlink(DATA, link)
    cmds = [a for a in _commands() if any("shared/data" in x for x in a)]
    assert len(cmds) >= 2
    stretch = {"segment": "470:520", "track": "0:40"}  # the measured part of each is slow
    _run_lines([[*a, "--frames", stretch[a[0]]] for a in cmds], capsys)


def test_the_watch_yaml_example_is_valid(tmp_path):
    from granvid.iot import load_config

    (block,) = _blocks("yaml")
    cfg = tmp_path / "watch.yml"
    cfg.write_text(block)
    s = load_config(cfg)
    assert s["mqtt"] == "mqtt://granvid@broker.local:1883/porch" and s["gpio_pin"] == 18
    assert s["source"] == "rtsp://cam.local/stream1" and s["height"] == 240
