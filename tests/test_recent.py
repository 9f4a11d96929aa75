"""The recent files list (display-free)."""

import os

from quadruped_gui.gui.recent import MAX_RECENT, RecentFiles, config_dir


def test_newest_first_without_duplicates_and_bounded(tmp_path):
    r = RecentFiles(tmp_path / "cfg" / "recent.json")
    assert r.items() == []
    for i in range(MAX_RECENT + 3):
        r.add(str(tmp_path / f"s{i}.json"))
    r.add(str(tmp_path / "s4.json"))
    r.add(str(tmp_path / "r.result.json"), "result")
    items = r.items()
    assert len(items) == MAX_RECENT
    assert items[0] == ("result", str((tmp_path / "r.result.json").resolve()))
    assert items[1][1].endswith("s4.json") and [p for _, p in items].count(items[1][1]) == 1
    r.remove(items[0][1])
    assert r.items()[0][1].endswith("s4.json")


def test_a_broken_file_counts_as_empty_and_is_replaced(tmp_path):
    p = tmp_path / "recent.json"
    p.write_text("{not json")
    r = RecentFiles(p)
    assert r.items() == []
    old = os.umask(0o022)
    try:
        r.add(str(tmp_path / "a.json"))
    finally:
        os.umask(old)
    assert r.items()[0][1].endswith("a.json") and (p.stat().st_mode & 0o777) == 0o644


def test_the_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path / "x"))
    assert config_dir() == tmp_path / "x"
    monkeypatch.delenv("QUADRUPED_GUI_CONFIG_DIR")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))
    assert config_dir() == tmp_path / "xdg" / "quadruped-gui"
