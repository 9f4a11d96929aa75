"""Recovery files (gui/recovery.py), display-free: where they go, how they are written,
which are offered."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

from builders import make_scenario
from quadruped_gui.gui import recovery
from quadruped_gui.gui.recovery import FORMAT, RecoveryFile, left_over, state_dir


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_state_dir_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("QUADRUPED_GUI_STATE_DIR", str(tmp_path / "s"))
    assert state_dir() == tmp_path / "s"
    monkeypatch.delenv("QUADRUPED_GUI_STATE_DIR")
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "xdg"))
    assert state_dir() == tmp_path / "xdg" / "quadruped-gui"
    monkeypatch.delenv("XDG_STATE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert state_dir() == tmp_path / "home" / ".local" / "state" / "quadruped-gui"


def test_keep_writes_0644_atomically_and_remove_removes(tmp_path):
    old = os.umask(0o077)  # the file is 0644 whatever the umask
    try:
        r = RecoveryFile(tmp_path / "state")
        s = make_scenario()
        assert r.keep(s.to_dict(), str(tmp_path / "walk.json"))
    finally:
        os.umask(old)
    assert r.path.parent == tmp_path / "state" and r.path.name.startswith(f"recovery-{os.getpid()}-")
    assert stat.S_IMODE(r.path.stat().st_mode) == 0o644
    d = json.loads(r.path.read_text())
    assert d["format"] == FORMAT and d["pid"] == os.getpid() and d["scenario"] == s.to_dict()
    assert d["file"] == str(tmp_path / "walk.json")
    assert [p.name for p in r.path.parent.iterdir()] == [r.path.name]  # no temporary left
    r.remove()
    assert not r.path.exists()
    r.remove()  # twice is fine


def test_each_window_has_its_own_file(tmp_path):
    assert RecoveryFile(tmp_path).path != RecoveryFile(tmp_path).path


def test_left_over_offers_the_files_of_dead_processes_only(tmp_path):
    s = make_scenario()
    mine = RecoveryFile(tmp_path)
    mine.keep(s.to_dict(), None)
    assert left_over(tmp_path) == []  # this process is alive
    pid = dead_pid()
    for n, when in ((1, 100.0), (2, 200.0)):
        (tmp_path / f"recovery-{pid}-{n}.json").write_text(json.dumps(
            {"format": FORMAT, "pid": pid, "written": when, "file": None, "scenario": s.to_dict()}))
    (tmp_path / f"recovery-{pid}-3.json").write_text("{not json")
    (tmp_path / f"recovery-{pid}-4.json").write_text(json.dumps({"format": "something else"}))
    found = left_over(tmp_path)
    assert [r.path.name for r in found] == [f"recovery-{pid}-2.json", f"recovery-{pid}-1.json"]
    assert found[0].scenario.to_dict() == s.to_dict() and found[0].file is None
    found[0].discard()
    assert not found[0].path.exists()
    assert (tmp_path / f"recovery-{pid}-3.json").exists()  # unreadable: left alone, never offered


def test_alive(monkeypatch):
    assert recovery._alive(os.getpid())
    assert not recovery._alive(dead_pid())
