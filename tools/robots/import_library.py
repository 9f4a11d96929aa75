"""Compute the library entries that come from URDF files, with the app's own importer
(quadruped_gui/model/importer.py): ``anymal_b`` and ``hyq``.

* ``anymal_b``: ANYbotics' ``anymal_b_simple_description`` (BSD-3-Clause), ``urdf/anymal.urdf``
  (the same file as tests/data/anymal_b.urdf), at the standing pose HFE ±0.4, KFE ∓0.8 rad
  (front/hind; legged_gym's ANYmal defaults), HAA 0.
* ``hyq``: TOWR's HyQ (``towr/include/towr/models/examples/hyq_model.h``, BSD-3-Clause): its
  mass, inertia and nominal stance; the legs (hips, segments, joint ranges and torque limits)
  from IIT's ``hyq-description`` (Apache-2.0), ``robots/hyq.urdf.xacro`` expanded with the
  ``xacro`` package (``pip install xacro``; the app never needs it), posed by inverse kinematics
  so that the feet stand at TOWR's nominal stance relative to the URDF's CoM.

    python tools/robots/import_library.py --anymal-b DIR --hyq DIR --towr DIR [--out FOLDER]

Each DIR is the repository's root (``ANYbotics/anymal_b_simple_description``,
``iit-DLSLab/hyq-description``, ``ethz-adrl/towr``); an entry whose sources are not given is
left as it is.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from quadruped_gui.model.importer import import_robot  # noqa: E402
from quadruped_gui.model.kinematics import inverse_kinematics  # noqa: E402
from quadruped_gui.model.robot import LIBRARY, robot_from_dict, robot_to_dict  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compute_library import write_entry  # noqa: E402  (the same entry writer)

ANYMAL_POSE = {f"{leg}_{j}": v for leg in ("LF", "RF", "LH", "RH")
               for j, v in (("HAA", 0.0), ("HFE", 0.4 if leg[1] == "F" else -0.4),
                            ("KFE", -0.8 if leg[1] == "F" else 0.8))}


def anymal_b(folder: Path):
    path = folder / "urdf" / "anymal.urdf"
    r = import_robot(path, pose=ANYMAL_POSE, name="ANYbotics ANYmal B", robot_id="anymal_b",
                     licence="BSD-3-Clause",
                     notes="ANYbotics' anymal_b_simple_description; standing pose HFE ±0.4, KFE ∓0.8 rad "
                           "(front/hind, legged_gym's ANYmal defaults), HAA 0. Its limits give ±9.42 rad "
                           "ranges, 80 N·m and 15 rad/s per joint.").robot
    source = dict(r.source, model="ANYbotics ANYmal B (anymal_b_simple_description)", file="urdf/anymal.urdf",
                  pose=dict(r.source["pose"], keyframe="HFE ±0.4, KFE ∓0.8 (front/hind)"))
    return dataclasses.replace(r, source=source)


def expand_xacro(folder: Path) -> Path:
    """hyq.urdf.xacro expanded (``$(find hyq_description)`` is the folder) into a temporary URDF."""
    tmp = Path(tempfile.mkdtemp())
    shutil.copytree(folder, tmp / "hyq_description", ignore=shutil.ignore_patterns(".git", "meshes"))
    for f in (tmp / "hyq_description").rglob("*.xacro"):
        f.write_text(f.read_text().replace("$(find hyq_description)", str(tmp / "hyq_description")))
    out = tmp / "hyq.urdf"
    text = subprocess.run([sys.executable, "-c", "import sys, xacro; sys.argv[0] = 'xacro'; xacro.main()",
                           str(tmp / "hyq_description" / "robots" / "hyq.urdf.xacro")],
                          check=True, capture_output=True, text=True).stdout
    out.write_text(text)
    return out


def towr_hyq(folder: Path) -> dict:
    text = (folder / "towr/include/towr/models/examples/hyq_model.h").read_text()
    nominal = {k: float(v) for k, v in re.findall(r"const double (\w)_nominal_b = (-?[\d.]+);", text)}
    m = re.search(r"SingleRigidBodyDynamics\(([^)]*)\)", text)
    mass, ixx, iyy, izz, ixy, ixz, iyz, _ = (float(v) for v in m.group(1).replace("\n", " ").split(","))
    # TOWR's BuildInertiaTensor puts −Ixy, −Ixz, −Iyz off the diagonal; ours are the matrix's entries
    return dict(mass=mass, inertia=(ixx, iyy, izz, -ixy, -ixz, -iyz), nominal=(nominal["x"], nominal["y"], nominal["z"]))


def hyq(hyq_folder: Path, towr_folder: Path):
    towr = towr_hyq(towr_folder)
    urdf = expand_xacro(hyq_folder)
    x, y, z = towr["nominal"]
    pose = None
    for _ in range(20):  # the pose moves the CoM a little: iterate until the feet stand still
        r = import_robot(urdf, pose=pose, robot_id="hyq").robot
        pose = {}
        for leg in r.legs:
            target = np.array([x * (1 if leg.name[1] == "F" else -1), y * leg.side, z + leg.foot_radius]) - np.array(leg.hip)
            ik = inverse_kinematics(leg, target)
            assert ik.reachable and ik.in_range, (leg.name, ik)
            pose.update({j.maker_name: float(j.to_maker(qk)) for j, qk in zip(leg.joints, ik.q)})
        feet = np.array([leg.foot for leg in r.legs])
        goal = np.array([[x * (1 if g.name[1] == "F" else -1), y * g.side, z] for g in r.legs])
        if np.abs(feet - goal).max() < 1e-11:
            break
    else:
        raise SystemExit("hyq: the standing pose did not converge")
    urdf_mass, urdf_inertia = r.mass, r.inertia
    legs = tuple(dataclasses.replace(g, foot=tuple(goal[k])) for k, g in enumerate(r.legs))
    source = {"model": "HyQ (TOWR's numbers; legs from IIT's hyq-description)",
              "file": "towr/include/towr/models/examples/hyq_model.h; hyq-description robots/hyq.urdf.xacro",
              "licence": "BSD-3-Clause (TOWR); Apache-2.0 (hyq-description)",
              "pose": {"keyframe": "TOWR's nominal stance (±0.31, ±0.29, −0.58) m, by inverse kinematics",
                       "joints": r.source["pose"]["joints"]},
              "notes": (f"Mass and inertia are TOWR's ({towr['mass']:g} kg); the hyq-description URDF gives "
                        f"{urdf_mass:.2f} kg and Ixx/Iyy/Izz {urdf_inertia[0]:.3f}/{urdf_inertia[1]:.3f}/"
                        f"{urdf_inertia[2]:.3f} kg·m² at this pose. Hips, segments, joint ranges (the URDF's "
                        "HAA −70°..25°, HFE, KFE 20°..140°), torque limits (150 N·m) and speed limits (12 rad/s) "
                        "from the URDF; the feet at TOWR's nominal stance, stand_height its 0.58 m.")}
    robot = dataclasses.replace(r, name="HyQ (IIT)", mass=towr["mass"], inertia=towr["inertia"],
                                stand_height=-z, legs=legs, source=source)
    return robot_from_dict(robot_to_dict(robot))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--anymal-b", type=Path, help="anymal_b_simple_description's root")
    ap.add_argument("--hyq", type=Path, help="hyq-description's root")
    ap.add_argument("--towr", type=Path, help="towr's root")
    ap.add_argument("--out", type=Path, default=LIBRARY)
    args = ap.parse_args(argv)
    robots = []
    if args.anymal_b:
        robots.append(anymal_b(args.anymal_b))
    if args.hyq and args.towr:
        robots.append(hyq(args.hyq, args.towr))
    for robot in robots:
        write_entry(robot, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
