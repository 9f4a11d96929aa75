"""Trajectory optimisation of an SRBD quadruped: the NLP of SPEC §3, solved by IPOPT.

The problem is built from components in ``quadruped_gui.nlp`` (``sparse``: layout and
blocks; ``groups``: constraint groups and the regulariser; ``problem``: the NLP; ``solve``: the
solve).  This module is the stable entry point: it re-exports the public API, so
``from quadruped_gui.trajopt import solve, SolveOptions, …`` keeps working.
"""

from __future__ import annotations

from .nlp.groups import (Dynamics, FinalOrientation, Friction, Group, Kinematics, NoSlip,  # noqa: F401
                         Regulariser, UnitQuaternion)
from .nlp.problem import (STATUS_OF_IPOPT, WARM_START_OPTIONS, QuadrupedNLP, SolveOptions, SolveResult,  # noqa: F401
                          check_linear_solver, linear_solver_available, solve_options)
from .nlp.solve import solve  # noqa: F401
from .nlp.sparse import INF, Assembler, Block, Layout  # noqa: F401
from .files.results import summary_message  # noqa: F401
from .schedule.gait import refuse_impossible_gait  # noqa: F401
from .srbd import exp_step, exp_step_hessian  # noqa: F401

__all__ = ["solve", "solve_options", "SolveOptions", "SolveResult", "QuadrupedNLP", "summary_message", "refuse_impossible_gait",
           "STATUS_OF_IPOPT", "exp_step", "exp_step_hessian", "Layout", "Block", "Assembler", "INF",
           "Group", "Dynamics", "FinalOrientation", "NoSlip", "Friction", "Kinematics", "UnitQuaternion",
           "Regulariser", "WARM_START_OPTIONS", "check_linear_solver", "linear_solver_available"]
