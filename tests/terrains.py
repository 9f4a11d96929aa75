"""Example terrain objects (the scenario key ``terrain``) for the tests: a kerb step-up, a
three-step stair with its landing, a ramp with a plateau, a gap, and the block of the issue
that asked for terrain (every feature overlapping the others). The robot of the examples
starts near x = 1 m and walks along +x; the features span y ∈ [−0.5, 2.5]. Also a sampler of
points in the edge bands, at the corners and anywhere over a terrain's features."""

import numpy as np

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


def points_near_edges(terrain, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """n points: a third within the bands of random edges (past their ends too), a third
    around the corners, a third anywhere over the features."""
    e = max(terrain.edge_smoothing, 1e-3)
    edges = terrain.edges()
    k = rng.integers(len(edges), size=n)
    a, b = edges[k, 0], edges[k, 1]
    lam = rng.uniform(-0.1, 1.1, size=(n, 1))
    along = a + lam * (b - a)
    unit = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    across = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    band = along + across * rng.uniform(-0.7 * e, 0.7 * e, size=(n, 1))
    corner = a + rng.uniform(-e, e, size=(n, 2))
    lo, hi = edges.reshape(-1, 2).min(0) - 0.2, edges.reshape(-1, 2).max(0) + 0.2
    anywhere = rng.uniform(lo, hi, size=(n, 2))
    p = np.concatenate([band, corner, anywhere])[rng.permutation(3 * n)[:n]]
    return p[:, 0], p[:, 1]
