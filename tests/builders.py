"""Scenario builders shared by the tests."""
import json
from pathlib import Path

from quadruped_gui.files.scenario import scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=None, gait=None,
                  start=(1.0, 1.0, 0.42), start_euler=(0.0, 0.0, 0.0), goal=(1.3, 1.0, 0.42),
                  goal_euler=(0.0, 0.0, 0.0), model=None, name="test", terrain=None):
    d = {"format": "quadruped-gui/scenario@1", "name": name,
         "timing": {"total_time": total_time, "cycle_period": cycle_period,
                    "gait_period": gait_period, "dt": dt},
         "initial": {"position": list(start), "euler_zyx_deg": list(start_euler)},
         "final": {"position": list(goal), "euler_zyx_deg": list(goal_euler)}}
    if gait is not None:
        d["gait"] = gait
    else:
        n = round(total_time / cycle_period)
        d["presets"] = presets or ["trot"] * n
    if model is not None:
        d["model"] = model
    if terrain is not None:
        d["terrain"] = terrain
    return scenario_from_dict(json.loads(json.dumps(d)))


