"""The Robot tab's robot selector (issue 21, "the window"): choosing a robot, the offer
to stand the start and goal at its height, its overrides, undo, robot files, the legs
drawn with knees, and the tab whole at laptop sizes."""

from __future__ import annotations

import json

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.gui.model_form import FILE_CHOICE, SEED_CHOICE  # noqa: E402
from quadruped_gui.model.robot import library_ids, library_robot, robot_json  # noqa: E402
from quadruped_gui.srbd import Model  # noqa: E402
from test_layout import descendants  # noqa: E402
from test_window import pump, running_app, show_tab, type_in  # noqa: E402


@pytest.fixture
def config_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.setenv("QUADRUPED_GUI_STATE_DIR", str(tmp_path / "state"))
    return tmp_path


@pytest.fixture
def app(config_dir):
    with running_app("thread", "1346x678+0+0") as a:
        yield a


def select(app, choice: str) -> None:
    """Pick ``choice`` in the selector as a user does (the combobox's value, then its event)."""
    mf = app.model_form
    show_tab(mf.selector)
    mf.robot_var.set(choice)
    mf.selector.event_generate("<<ComboboxSelected>>")
    pump(app.root, 0.1)


def canvas_keys(app) -> set:
    cv = app.view.canvas3d
    cv.draw()
    return set(cv._items)


def test_choosing_a_robot_offers_its_stand_height_and_undo_brings_the_seed_back(app):
    mf, doc = app.model_form, app.doc
    show_tab(mf.frame)
    pump(app.root, 0.1)
    assert mf.selector.cget("values")[0] == SEED_CHOICE and FILE_CHOICE in mf.selector.cget("values")
    assert set(library_ids()) <= set(mf.selector.cget("values"))
    assert mf.seed_frame.winfo_ismapped() and not mf.robot_frame.winfo_ismapped()
    assert ("robot", 1, "leg", 0) in canvas_keys(app)  # the seed: hip → foot
    select(app, "unitree_go2")
    assert doc.model.robot.id == "unitree_go2" and doc.model.friction == Model().friction
    assert app.edit_menu.entrycget(0, "label") == "Undo robot unitree_go2"
    assert mf.robot_frame.winfo_ismapped() and not mf.seed_frame.winfo_ismapped()
    assert not mf.adjust_button.winfo_ismapped()  # "adjust I" is the seed's box only
    assert mf.fields is mf.robot_fields and mf.fields["mass"].var.get() == "15.2064"
    assert mf.fields["stand_height"].var.get() == f"{library_robot('unitree_go2').stand_height:.6g}"
    keys = canvas_keys(app)
    assert {("robot", 1, "thigh", 0), ("robot", 1, "shank", 3), ("robot", 1, "knee", 2)} <= keys
    assert ("robot", 1, "leg", 0) not in keys
    # The offer: the start and goal are at the seed's 0.42 m.
    assert mf.prompt_shown and "0.267 m" in mf.prompt_var.get()
    assert mf.heights_button.cget("text") == "set both to 0.267 m"
    mf.heights_button.invoke()
    pump(app.root, 0.1)
    h = round(doc.model.stand_height, 6)
    assert doc.initial.position[2] == doc.final.position[2] == h and not mf.prompt_shown
    assert float(app.motion_form.fields["initial.pz"].var.get()) == pytest.approx(h, abs=1e-4)
    assert app.edit_menu.entrycget(0, "label") == "Undo start and goal heights"
    app.undo()
    assert doc.initial.position[2] == 0.42 and doc.model.robot is not None
    app.undo()
    pump(app.root, 0.1)
    assert doc.model == Model() and mf.robot_var.get() == SEED_CHOICE
    assert mf.seed_frame.winfo_ismapped() and not mf.robot_frame.winfo_ismapped()
    assert mf.fields is mf.seed_fields and mf.fields["mass"].var.get() == "30.4214"
    assert ("robot", 1, "leg", 0) in canvas_keys(app)
    app.redo()
    pump(app.root, 0.1)
    assert mf.robot_var.get() == "unitree_go2" and mf.robot_frame.winfo_ismapped()


def test_keeping_the_heights_or_choosing_at_the_robots_height_offers_nothing(app):
    mf, doc = app.model_form, app.doc
    select(app, "anymal_c")
    assert mf.prompt_shown
    mf.hide_prompt()
    assert not mf.prompt_shown and doc.initial.position[2] == 0.42
    doc.set_stand_heights()
    select(app, SEED_CHOICE)
    select(app, "anymal_c")  # the poses are at its height already
    assert not mf.prompt_shown


def test_a_robots_override_is_undoable_and_a_refused_one_shows_under_its_field(app):
    mf, doc = app.model_form, app.doc
    select(app, "unitree_go2")
    type_in(mf.fields["mass"], "15.74")
    assert doc.model.mass == 15.74 and app.edit_menu.entrycget(0, "label") == "Undo mass"
    assert "the robot's own: mass 15.2064" in mf.robot_info.get()
    assert doc.to_dict()["model"] == {"robot": "unitree_go2", "mass": 15.74, "gravity": 9.81, "friction": 1.0}
    type_in(mf.fields["stand_height"], "0.9")
    pump(app.root, 0.1)
    f = mf.fields["stand_height"]
    assert "stand height: at 0.9 m the LF foot is beyond its reach" in mf.messages.get()
    assert f.entry.instate(["invalid"]) and mf.messages.under is f and doc.model.stand_height < 0.3
    type_in(mf.fields["friction"], "0.7")  # a field both kinds share
    assert doc.model.friction == 0.7 and doc.model.mass == 15.74
    mf.own_values_button.invoke()
    assert doc.model.mass == library_robot("unitree_go2").mass and doc.model.friction == 0.7
    app.undo()
    assert doc.model.mass == 15.74


def test_a_robot_file_chosen_is_offered_again_and_a_bad_one_is_refused_in_the_tab(app, tmp_path):
    mf, doc = app.model_form, app.doc
    f = tmp_path / "mine.json"
    f.write_text(robot_json(library_robot("unitree_go1")))
    app.ask_open_path = lambda title, types: str(f)
    select(app, FILE_CHOICE)
    assert doc.model.robot.id == "unitree_go1" and mf.robot_var.get() == "file: mine.json"
    assert "file: mine.json" in mf.selector.cget("values") and str(f) in mf.robot_title.get()
    select(app, SEED_CHOICE)
    select(app, "file: mine.json")
    assert doc.model.robot.id == "unitree_go1"
    # Saved: the file is named relative to the scenario.
    (tmp_path / "scen").mkdir()
    assert app.save_to(str(tmp_path / "scen" / "s.json"))
    assert json.loads((tmp_path / "scen" / "s.json").read_text())["model"]["robot"] == "../mine.json"
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    app.ask_open_path = lambda title, types: str(bad)
    select(app, FILE_CHOICE)
    assert doc.model.robot.id == "unitree_go1" and mf.robot_var.get() == "file: mine.json"
    assert "Cannot use this robot" in mf.selector_error.get() and mf.selector_message.winfo_ismapped()
    app.ask_open_path = lambda title, types: ""  # cancelled: nothing changes
    select(app, FILE_CHOICE)
    assert mf.robot_var.get() == "file: mine.json"


def test_the_legs_unfold_one_at_a_time(app):
    mf = app.model_form
    select(app, "anymal_c")
    assert not mf.legs_frame.winfo_ismapped()
    mf.legs_button.invoke()
    pump(app.root, 0.1)
    assert mf.legs_frame.winfo_ismapped()
    assert mf.leg_geometry.get().startswith("hip (0.299, 0.104,")
    mf.leg_var.set("LH")
    mf._show_leg()
    assert "knee bends forward" in mf.leg_geometry.get() and "the rule (s = " in mf.leg_box.get()
    assert [c.get() for c in mf.joint_cells[0]][0] == "haa"
    mf.legs_button.invoke()
    pump(app.root, 0.1)
    assert not mf.legs_frame.winfo_ismapped()


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_the_robot_tab_is_whole_in_the_side_panel(config_dir, geometry):
    """Every label, entry and button of a robot's tab (the offer shown, the legs unfolded)
    lies inside the side panel and is as wide as it asks."""
    with running_app("thread", geometry) as app:
        mf = app.model_form
        select(app, "anymal_c")
        mf.legs_button.invoke()
        mf.leg_var.set("LH")  # the longest lines: its hip flexion offset
        mf._show_leg()
        assert mf.prompt_shown
        pump(app.root, 0.3)
        side = app.side
        right = min(mf.frame.winfo_rootx() + mf.frame.winfo_width(), side.winfo_rootx() + side.winfo_width())
        seen = 0
        for w in descendants(mf.frame):
            if not w.winfo_ismapped() or w.winfo_class() not in ("TLabel", "TEntry", "TCombobox", "TButton",
                                                                   "TCheckbutton", "TRadiobutton"):
                continue
            what = (w.winfo_class(), str(w.cget("text")) if w.winfo_class() != "TEntry" else "")
            assert w.winfo_rootx() + w.winfo_width() <= right, what
            assert w.winfo_width() >= w.winfo_reqwidth() - 1, (what, w.winfo_width(), w.winfo_reqwidth())
            seen += 1
        assert seen > 40
