"""Solve a built QP: through qpsolvers by name, or by a native solver object kept warm.

:func:`solve_qp` solves one ``qpsolvers.Problem`` with any installed solver and
tight tolerances.  A control loop builds one backend with :func:`make_solver`:
``native=True`` gives, for ``daqp``, a direct call warm-started from the last
active set, and for ``proxqp`` a dense ``proxsuite`` QP object set up once and
updated each step; other solvers go through qpsolvers.  Every path returns a
``qpsolvers.Solution``: test ``found``, never ``x is None`` (OSQP leaves garbage
in ``x`` on failure).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Protocol

import daqp
import numpy as np
import proxsuite
import qpsolvers
from qpsolvers import Problem, Solution
from qpsolvers.warnings import SparseConversionWarning

from locoman.errors import SolverError

if TYPE_CHECKING:
    from .in_place import InPlaceQp

TOLERANCES: dict[str, dict] = {
    "osqp": {
        "eps_abs": 1e-10,
        "eps_rel": 1e-10,
        "polishing": True,
        "max_iter": 200000,
        "raise_error": False,
    },
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "daqp": {},
}
"""Settings :func:`solve_qp` passes by default: the 1e-6 consistency checks need them."""


def check_solver(name: str) -> str:
    """Return ``name`` if qpsolvers can use that solver here; raise SolverError otherwise."""
    installed = list(qpsolvers.available_solvers)
    if name not in installed:
        raise SolverError(
            f"unknown or uninstalled QP solver '{name}'; installed solvers: "
            f"{', '.join(installed) or 'none'}; add one with: pip install qpsolvers[{name}]"
        )
    return name


def check_positive_semidefinite(P: np.ndarray, tolerance: float = 1e-9) -> None:
    """Raise SolverError if the symmetric matrix P has an eigenvalue below -tolerance * scale."""
    if P.shape[0] == 0:
        return
    eigenvalues = np.linalg.eigvalsh(0.5 * (P + P.T))
    scale = max(1.0, float(np.max(np.abs(eigenvalues))))
    if eigenvalues[0] < -tolerance * scale:
        raise SolverError(
            f"matrix P is not positive semi-definite (smallest eigenvalue {eigenvalues[0]:.3g}): "
            "the QP is not convex; check that every task weight is >= 0"
        )


def _failed(problem: Problem, reason: str) -> Solution:
    solution = Solution(problem)
    solution.found = False
    solution.extras = {"error": reason}
    return solution


def solve_qp(
    problem: Problem, solver: str = "daqp", check_convexity: bool = True, **settings
) -> Solution:
    """Return the solution of ``problem`` by ``solver`` via qpsolvers (``found`` says if it holds).

    A backend exception (e.g. OSQP refusing a matrix) becomes ``found = False``
    with the message in ``extras["error"]``, so that a control loop can fall back;
    a backend's warnings (OSQP's exit status) go to ``extras["warnings"]``.
    """
    check_solver(solver)
    if check_convexity:
        check_positive_semidefinite(problem.P)
    options = {**TOLERANCES.get(solver, {}), **settings}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("ignore", SparseConversionWarning)
        warnings.simplefilter("always", UserWarning)
        try:
            solution = qpsolvers.solve_problem(problem, solver=solver, **options)
        except Exception as exc:  # noqa: BLE001 -- any backend failure is a failed solve
            return _failed(problem, f"{solver}: {exc}")
    if caught:  # e.g. "OSQP exited with status 'primal infeasible'": kept with the solution
        solution.extras = {**(solution.extras or {}), "warnings": [str(w.message) for w in caught]}
    return solution


class QpBackend(Protocol):
    """What a control loop calls each step."""

    name: str

    def solve(self, problem: Problem) -> Solution:
        """Return the solution of ``problem``."""


class QpsolversBackend:
    """Solve each problem through :func:`solve_qp` (the solver set up anew every call)."""

    def __init__(self, name: str) -> None:
        self.name = check_solver(name)

    def solve(self, problem: Problem) -> Solution:
        """Return :func:`solve_qp`'s solution (convexity holds by construction in build_qp)."""
        return solve_qp(problem, self.name, check_convexity=False)


class DaqpBackend:
    """DAQP called directly, warm-started with the previous solution's active set.

    DAQP's multipliers are positive at an active upper bound and negative at an
    active lower bound; its sense bits are ACTIVE = 1, LOWER = 2, IMMUTABLE = 4.
    :meth:`solve` (a ``Problem``, one ``daqp.solve`` call) marks each constraint
    active at the side its multiplier says (1 or 3): with the side lost, every
    active lower bound is first tried at its upper bound and the warm start takes
    more iterations than a cold one.  :meth:`solve_in_place` keeps a ``daqp.Model``
    whose workspace carries the active set, sides included, from one solve to the next.
    """

    name = "daqp"

    def __init__(self, warm_start: bool = True) -> None:
        self.warm_start = warm_start
        self._warm: np.ndarray | None = None
        self._shape: tuple[int, int, int] | None = None
        self._model: daqp.Model | None = None
        self._model_shape: tuple[int, int, int] | None = None
        self._model_warm = False

    def _setup(self, n: int, neq: int, nin: int) -> None:
        self._shape = (n, neq, nin)
        self._unbounded = np.full(n, np.inf)
        self._no_lower = np.full(nin, -np.inf)
        self._empty = np.zeros((0, n))
        self._sense = np.zeros(n + neq + nin, dtype=np.int32)
        self._sense[n : n + neq] = 5  # ACTIVE | IMMUTABLE
        self._warm = None

    def solve(self, problem: Problem) -> Solution:
        """Return DAQP's solution; box bounds are passed as DAQP's simple bounds."""
        n = len(problem.q)
        neq = 0 if problem.A is None else problem.A.shape[0]
        nin = 0 if problem.G is None else problem.G.shape[0]
        if self._shape != (n, neq, nin):
            self._setup(n, neq, nin)
        lb = -self._unbounded if problem.lb is None else problem.lb
        ub = self._unbounded if problem.ub is None else problem.ub
        if neq and nin:
            matrix = np.vstack([problem.A, problem.G])
            upper = np.concatenate([ub, problem.b, problem.h])
            lower = np.concatenate([lb, problem.b, self._no_lower])
        elif neq:
            matrix = problem.A
            upper, lower = np.concatenate([ub, problem.b]), np.concatenate([lb, problem.b])
        elif nin:
            matrix = problem.G
            upper, lower = np.concatenate([ub, problem.h]), np.concatenate([lb, self._no_lower])
        else:
            matrix, upper, lower = self._empty, ub, lb
        return self._solve(problem, problem.P, problem.q, matrix, upper, lower, self._sense, neq)

    def solve_in_place(self, qp: InPlaceQp) -> Solution:
        """Return DAQP's solution of the preallocated QP, through one ``daqp.Model``.

        The model's workspace is allocated on the first call and updated with the QP's
        arrays afterwards; DAQP then starts from the active set, sides included, that
        its last solve left (unless ``warm_start`` is False or that solve failed: the
        QP's own sense is passed again).  A refused update (a QP DAQP cannot take, e.g.
        crossed bounds) is a failed solve, and the next call sets the model up anew.
        """
        shape = (qp.nx, qp.n_equalities, len(qp.C))
        if self._model is None or self._model_shape != shape:
            self._model, self._model_shape = daqp.Model(), shape
            flag = self._model.setup(qp.H, qp.f, qp.C, qp.upper, qp.lower, qp.sense)[0]
        else:
            rows = qp.C if len(qp.C) else None  # the model's update refuses a 0-row matrix
            sense = None if self.warm_start and self._model_warm else qp.sense
            flag = self._model.update(qp.H, qp.f, rows, qp.upper, qp.lower, sense)
        if flag < 0:
            self._model = None
            solution = _failed(qp, f"daqp: the workspace refused the QP (exit flag {flag})")
            solution.extras["exitflag"] = int(flag)
            return solution
        x, fval, exitflag, info = self._model.solve()
        solution = Solution(qp)
        solution.found = self._model_warm = bool(exitflag >= 1)
        solution.extras = {"exitflag": int(exitflag), "iterations": info["iterations"]}
        if solution.found:
            solution.x = x
            solution.obj = fval
        return solution

    def _solve(self, problem, H, f, C, upper, lower, sense, neq: int) -> Solution:
        """Return the solution of DAQP's call; keep its active set, with sides, for the next.

        ``sense`` is the template (0, equalities 5); the kept array is the whole sense of
        the next call, so that a warm start costs no merge with the template.
        """
        warm = self._warm
        x, fval, exitflag, info = daqp.solve(H, f, C, upper, lower, sense if warm is None else warm)
        solution = Solution(problem)
        solution.found = bool(exitflag >= 1)
        solution.extras = {"exitflag": int(exitflag), "iterations": info["iterations"]}
        if solution.found:
            solution.x = x
            solution.obj = fval
            if self.warm_start:
                # sign(lambda) & 3 in two's complement: -1 -> 3 (ACTIVE | LOWER), 1 -> 1, 0 -> 0
                warm = np.sign(info["lam"]).astype(np.int32)
                warm &= 3
                if neq:
                    n = len(f)
                    warm[n : n + neq] = sense[n : n + neq]  # equalities keep their own sense
                self._warm = warm
        else:
            self._warm = None
        return solution


class ProxqpBackend:
    """A dense ProxQP object set up on the first call, then updated and warm-started."""

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-10) -> None:
        self.eps_abs = eps_abs
        self._qp = None
        self._dims: tuple[int, int, int] | None = None

    def solve(self, problem: Problem) -> Solution:
        """Return ProxQP's solution (status PROXQP_SOLVED counts as found)."""
        n = len(problem.q)
        neq = 0 if problem.A is None else problem.A.shape[0]
        nin = 0 if problem.G is None else problem.G.shape[0]
        lower = None if problem.h is None else np.full(nin, -1e20)
        lb = np.full(n, -1e20) if problem.lb is None else np.maximum(problem.lb, -1e20)
        ub = np.full(n, 1e20) if problem.ub is None else np.minimum(problem.ub, 1e20)
        args = (problem.P, problem.q, problem.A, problem.b, problem.G, lower, problem.h, lb, ub)
        if self._dims != (n, neq, nin):
            qp = proxsuite.proxqp.dense.QP(n, neq, nin, True)
            qp.settings.eps_abs = self.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            qp.init(*args)
            self._qp, self._dims = qp, (n, neq, nin)
        else:
            self._qp.update(*args)
        self._qp.solve()
        results = self._qp.results
        solution = Solution(problem)
        solution.found = results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        solution.extras = {"status": str(results.info.status), "iterations": results.info.iter}
        if solution.found:
            solution.x = results.x.copy()
            solution.obj = results.info.objValue
        return solution


NATIVE_BACKENDS = {"daqp": DaqpBackend, "proxqp": ProxqpBackend}
"""Solvers with a native, warm-started path."""


def make_solver(name: str = "daqp", native: bool = True) -> QpBackend:
    """Return a backend for ``name``: native and warm-started when available and asked for."""
    check_solver(name)
    if native and name in NATIVE_BACKENDS:
        return NATIVE_BACKENDS[name]()
    return QpsolversBackend(name)
