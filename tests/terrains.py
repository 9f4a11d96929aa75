"""Example terrain objects (the scenario key ``terrain``) for the tests: a kerb step-up, a
three-step stair with its landing, a ramp with a plateau, a gap, and the block of the issue
that asked for terrain (every feature overlapping the others). The robot of the examples
starts near x = 1 m and walks along +x; the features span y ∈ [−0.5, 2.5]."""

KERB = {"edge_smoothing": 0.02, "features": [
    {"kind": "box", "center": [3.0, 1.0], "size": [2.0, 3.0], "height": 0.08, "yaw_deg": 0.0}]}

STAIRS = {"edge_smoothing": 0.02, "features": [
    {"kind": "stairs", "start": [2.0, 1.0], "direction_deg": 0.0, "width": 3.0,
     "run": 0.35, "rise": 0.05, "count": 3},
    # the landing: the stairs' top height, from count·run = 1.05 m after the first riser
    {"kind": "box", "center": [4.05, 1.0], "size": [2.0, 3.0], "height": 0.15, "yaw_deg": 0.0}]}

RAMP_PLATEAU = {"edge_smoothing": 0.02, "features": [
    {"kind": "ramp", "start": [2.0, 1.0], "direction_deg": 0.0, "width": 3.0, "length": 1.0, "rise": 0.15},
    {"kind": "box", "center": [3.75, 1.0], "size": [1.5, 3.0], "height": 0.15, "yaw_deg": 0.0}]}

GAP = {"edge_smoothing": 0.02, "features": [
    {"kind": "gap", "start": [2.3, 1.0], "direction_deg": 0.0, "width": 3.0, "length": 0.2, "depth": 1.0}]}

ISSUE_BLOCK = {
    "edge_smoothing": 0.02,
    "features": [
        {"kind": "box", "center": [3.25, 1.0], "size": [2.5, 3.0], "height": 0.08, "yaw_deg": 0},
        {"kind": "stairs", "start": [1.8, 1.0], "direction_deg": 0, "width": 3.0,
         "run": 0.35, "rise": 0.05, "count": 3},
        {"kind": "ramp", "start": [1.6, 1.0], "direction_deg": 0, "width": 3.0,
         "length": 1.0, "rise": 0.20},
        {"kind": "gap", "start": [1.9, 1.0], "direction_deg": 0, "width": 3.0, "length": 0.20},
    ]}

# every key written (what terrain_to_dict gives back exactly)
CANONICAL = {"kerb": KERB, "stairs": STAIRS, "ramp_plateau": RAMP_PLATEAU, "gap": GAP}
EXAMPLES = {**CANONICAL, "issue_block": ISSUE_BLOCK}

# turned and overlapping features, small and large smoothing: for the derivative tests
TURNED = {"edge_smoothing": 0.05, "features": [
    {"kind": "box", "center": [0.3, -0.2], "size": [0.8, 0.5], "height": 0.12, "yaw_deg": 30.0},
    {"kind": "box", "center": [0.5, 0.1], "size": [0.6, 0.9], "height": -0.07, "yaw_deg": -65.0},
    {"kind": "stairs", "start": [-0.4, 0.6], "direction_deg": 120.0, "width": 0.9,
     "run": 0.2, "rise": 0.04, "count": 4},
    {"kind": "ramp", "start": [-0.8, -0.6], "direction_deg": -45.0, "width": 0.7, "length": 0.6, "rise": 0.1},
    {"kind": "gap", "start": [0.9, -0.7], "direction_deg": 200.0, "width": 0.5, "length": 0.3, "depth": 0.4}]}
