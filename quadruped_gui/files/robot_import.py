"""``quadruped-gui import-robot FILE.urdf|FILE.xml --out ROBOT.json``: a robot file from a URDF
or MJCF (the reading is ``model.importer``'s; this module parses the arguments and writes the
file atomically)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError
from ..model.importer import ImportedRobot, import_robot
from ..model.robot import robot_json
from .atomic import write_text_atomic


def parse_pose(text: str | None) -> dict | None:
    """``"LF_HFE=0.4,LF_KFE=-0.8"`` → {name: value} (rad); ``InputError`` naming the bad item."""
    if not text:
        return None
    out = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            raise InputError(f"--pose: expected JOINT=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--pose {name.strip()}: expected a number (rad), got {value!r}") from None
    return out


def parse_feet(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    if len(names) != 4 or not all(names):
        raise InputError(f"--feet: expected 4 names LF,LH,RF,RH, got {text!r}")
    return names


def write_robot(path, imported: ImportedRobot) -> None:
    """Write the robot file at ``path`` atomically (its folder must exist)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"--out: no folder {path.parent}")
    write_text_atomic(path, robot_json(imported.robot))


def import_file(source, out, *, feet=None, pose=None, name=None, keyframe=None, licence="") -> ImportedRobot:
    """Import ``source`` and write the robot file ``out`` (its id is ``out``'s name)."""
    out = Path(out)
    if out.suffix.lower() != ".json":
        raise InputError(f"--out: a robot file ends in .json, got {out.name!r}")
    imported = import_robot(source, feet=feet, pose=pose, name=name, robot_id=out.stem, keyframe=keyframe,
                            licence=licence)
    write_robot(out, imported)
    return imported


def summary(imported: ImportedRobot) -> list[str]:
    """Lines saying what was imported (mass, inertia, height, each leg's joints and foot)."""
    r = imported.robot
    lines = [f"{r.name}: {r.mass:.2f} kg, Ixx/Iyy/Izz {r.inertia[0]:.3f}/{r.inertia[1]:.3f}/{r.inertia[2]:.3f} "
             f"kg·m², stand_height {r.stand_height:.3f} m; pose from {imported.pose_from}"]
    for g in r.legs:
        joints, foot = imported.legs[g.name]
        lines.append(f"  {g.name} ({g.maker_name}): {', '.join(joints)}; foot {foot} (radius {g.foot_radius:.3f} m); "
                     f"hip ({g.hip[0]:.3f}, {g.hip[1]:.3f}, {g.hip[2]:.3f}) m, thigh/shank {g.thigh:.3f}/{g.shank:.3f} m, "
                     f"knee {g.knee}")
    return lines


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="the robot's URDF (.urdf) or MJCF (.xml) file; meshes are not needed")
    p.add_argument("--out", required=True, help="the robot file to write (ROBOT.json)")
    p.add_argument("--feet", metavar="LF,LH,RF,RH", default=None,
                   help="the feet's link, site or geom names in the order LF,LH,RF,RH (default: found)")
    p.add_argument("--pose", metavar="JOINT=VALUE,…", default=None,
                   help="the standing pose: the maker's joint angles, rad (over a keyframe; joints not "
                        "named stay at the keyframe's or zero)")
    p.add_argument("--keyframe", metavar="NAME", default=None,
                   help="the MJCF keyframe of the standing pose (default: one named like home or stand, else the first)")
    p.add_argument("--name", default=None, help="the robot's readable name (default: the file's robot name)")
    p.add_argument("--licence", default="", help="the model file's licence, recorded in the robot file's source")


def run(args) -> int:
    imported = import_file(args.file, args.out, feet=parse_feet(args.feet), pose=parse_pose(args.pose),
                           name=args.name, keyframe=args.keyframe, licence=args.licence)
    for line in summary(imported):
        print(line)
    print(f"wrote {args.out}")
    return 0
