"""Wrench distribution QP, eq. (11)-(17): problem.py (data, rows, scaling, check), solver.py (the
staged solver of Sec. II-E), tick.py (the per-tick hard stage), backends.py (qpOASES, DAQP, Clarabel)."""

from hwbc_cli.control.wrench_qp.problem import WrenchProblem, WrenchQPError, WrenchSolution
from hwbc_cli.control.wrench_qp.solver import WrenchQP
from hwbc_cli.control.wrench_qp.tick import FixedWrenchQP

__all__ = ["FixedWrenchQP", "WrenchProblem", "WrenchQP", "WrenchQPError", "WrenchSolution"]
