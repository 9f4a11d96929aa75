"""Merged edits in the document (display-free): one paint drag or goal drag is one undo
step, and undo then redo restore all of it."""
import numpy as np

from quadruped_gui.files.scenario import Pose
from quadruped_gui.gui.document import Document


def test_redo_after_a_merged_paint_restores_every_cell_of_the_stroke():
    doc = Document()
    doc.clear_grid()
    cells = doc.cells.copy()
    stroke = [(0, 2), (0, 3), (1, 3), (2, 3), (3, 4)]
    for leg, slot in stroke:  # one drag over five cells
        cells[leg, slot] = True
        assert doc.set_cells(cells, "paint", merge="drag")
    doc.end_merge()
    painted = doc.cells.copy()
    assert painted.sum() == len(stroke)
    assert doc.undo() and not doc.cells.any() and doc.redo_label == "paint"
    assert doc.redo()
    np.testing.assert_array_equal(doc.cells, painted)
    assert doc.undo_label == "paint" and doc.redo_label is None
    # and again, after a second undo/redo round
    doc.undo()
    doc.redo()
    np.testing.assert_array_equal(doc.cells, painted)
    doc.undo()
    assert doc.undo_label == "new grid"


def test_redo_after_a_merged_goal_drag_restores_the_last_pose():
    doc = Document()
    start = doc.final
    for x in (2.1, 2.2, 2.3):
        doc.set_pose("final", Pose((x, 1.0, 0.42)), merge="goal drag")
    doc.end_merge()
    doc.undo()
    assert doc.final == start
    doc.redo()
    assert doc.final.position[0] == 2.3


def test_edits_without_a_merge_key_are_steps_of_their_own():
    doc = Document()
    doc.set_name("a")
    doc.set_name("b")
    doc.set_pose("final", Pose((2.5, 1.0, 0.42)))
    doc.undo()
    assert doc.name == "b" and doc.final.position[0] == 2.0
    doc.undo()
    assert doc.name == "a"
    doc.undo()
    assert doc.name == "untitled" and doc.undo_label is None
