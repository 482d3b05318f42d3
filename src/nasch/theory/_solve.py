"""The one nonlinear solver of the theories: damped fixed-point iteration, then Newton.

Every analytical method reduces its stationary state to ``residual(x) = 0`` (and usually
also to a fixed-point map ``x = F(x)`` such as one step of a master equation followed by a
normalisation). The fixed-point map is cheap and globally robust but converges only
linearly; Newton converges quadratically once close. :func:`solve` runs the damped map until
it stalls or reaches a switch tolerance and then polishes with Newton on ``residual``, using
the analytic Jacobian when the caller has one (dense or scipy sparse) and a forward-difference
Jacobian otherwise. It never returns an unconverged ``x``: it raises
:class:`ConvergenceError`, whose message gives the residual reached and the iterations.
"""

from __future__ import annotations

import numbers
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..params import ParameterError, check_int

__all__ = ["ConvergenceError", "SolveReport", "check_tolerance", "solve"]

#: Largest system for which the finite-difference Jacobian is formed (one residual call per
#: unknown, a dense n x n matrix).
FD_MAX_UNKNOWNS = 2000
#: Bordered (KKT) systems up to this size are solved densely (LAPACK beats sparse LU there).
DENSE_MAX = 3000


class ConvergenceError(RuntimeError):
    """The solver stopped before the residual reached the tolerance.

    Parameters
    ----------
    message : str
        What failed, with the residual reached and the iterations.
    report : SolveReport
        How the failed solve went; kept as the attribute ``report``.
    """

    def __init__(self, message: str, report: SolveReport) -> None:
        super().__init__(message)
        self.report = report


@dataclass(frozen=True)
class SolveReport:
    """How a solve went.

    Attributes
    ----------
    residual : float
        Max-norm of ``residual(x)`` at the returned (or last) ``x``.
    iterations : int
        Fixed-point plus Newton iterations.
    seconds : float
        Wall time of the solve.
    converged : bool
        ``residual <= tol``.
    fixed_point_iterations, newton_iterations : int
        The two phases separately.
    name : str
        The name of the system, used in error messages.
    """

    residual: float
    iterations: int
    seconds: float
    converged: bool
    fixed_point_iterations: int = 0
    newton_iterations: int = 0
    name: str = "system"


def _norm(r: np.ndarray) -> float:
    if r.size == 0:
        return 0.0
    value = float(np.max(np.abs(r)))
    return value if np.isfinite(value) else np.inf


def check_tolerance(name: str, value: object, *, high: float = np.inf, zero: bool = False) -> float:
    """Return ``value`` as a float if it is a real number in (0, high].

    Parameters
    ----------
    name : str
        The option's name, for the error message.
    value : object
        The value to check.
    high : float
        The largest value allowed; ``high = inf`` itself is excluded.
    zero : bool
        Allow 0 too: the range is then [0, high].

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ParameterError
        Naming ``name``, if ``value`` is not a real number in the range (a bool or NaN is
        not).
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if ok:  # NaN fails both comparisons
        above = value >= 0.0 if zero else value > 0.0
        ok = above and (value <= high if high < np.inf else value < np.inf)
    if not ok:
        low = "[0" if zero else "(0"
        top = "inf)" if high == np.inf else f"{high:g}]"
        raise ParameterError(f"{name} must be a number in {low}, {top}, got {value!r}")
    return float(value)


def _check_options(x0, damping, tol, max_iter, fixed_point_iter, switch_tol, polish_tol):
    """``x0`` as a new float array, after checking every option of :func:`solve`."""
    if not (isinstance(damping, numbers.Real) and 0.0 < damping <= 1.0):
        raise ParameterError(f"damping must be in (0, 1], got {damping!r}")
    check_tolerance("tol", tol)
    check_tolerance("switch_tol", switch_tol, zero=True)
    if polish_tol is not None:
        check_tolerance("polish_tol", polish_tol)
    check_int("max_iter", max_iter, low=0)
    check_int("fixed_point_iter", fixed_point_iter, low=0)
    try:
        x = np.array(x0, dtype=float, copy=True)
    except (TypeError, ValueError):
        raise ParameterError(f"x0 must be a 1-d array of numbers, got {x0!r}") from None
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise ParameterError(f"x0 must be a finite 1-d array, got shape {x.shape}")
    return x


def _fd_jacobian(residual: Callable, x: np.ndarray, r0: np.ndarray) -> np.ndarray:
    jac = np.empty((r0.size, x.size))
    for k in range(x.size):
        # Step ~ sqrt(machine eps) relative to the component: the usual optimum for forward
        # differences, giving a Jacobian good to ~1e-8, enough for Newton to reach 1e-10+.
        h = 1.49e-8 * max(1.0, abs(x[k]))
        xk = x.copy()
        xk[k] += h
        jac[:, k] = (np.asarray(residual(xk), dtype=float) - r0) / h
    return jac


def _newton_step(jac, r: np.ndarray) -> np.ndarray:
    if scipy.sparse.issparse(jac):
        # A singular sparse Jacobian is an error here, not a warning and a NaN step.
        with warnings.catch_warnings():
            warnings.simplefilter("error", scipy.sparse.linalg.MatrixRankWarning)
            return _sparse_step(jac, r)
    return _dense_step(jac, r)


def _sparse_step(jac, r: np.ndarray) -> np.ndarray:
    jac = scipy.sparse.csc_matrix(jac)
    if jac.shape[0] == jac.shape[1]:
        return scipy.sparse.linalg.spsolve(jac, -r)
    # Over-determined (redundant equations kept for safety): normal equations.
    jt = jac.T.tocsc()
    return scipy.sparse.linalg.spsolve((jt @ jac).tocsc(), -(jt @ r))


def _bordered_step(jac, a_mat, r: np.ndarray, ra: np.ndarray) -> np.ndarray:
    m = r.size
    rhs = -np.concatenate((r, ra))
    if scipy.sparse.issparse(jac) or scipy.sparse.issparse(a_mat):
        if m + a_mat.shape[0] <= DENSE_MAX:
            jac = jac.toarray() if scipy.sparse.issparse(jac) else jac
            a_mat = a_mat.toarray() if scipy.sparse.issparse(a_mat) else a_mat
        else:
            a_sp = scipy.sparse.csr_matrix(a_mat)
            kkt = scipy.sparse.bmat([[jac, a_sp.T], [a_sp, None]], format="csc")
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.sparse.linalg.MatrixRankWarning)
                return scipy.sparse.linalg.spsolve(kkt, rhs)[:m]
    a_mat = np.asarray(a_mat, dtype=float)
    kkt = np.block(
        [[np.asarray(jac, dtype=float), a_mat.T], [a_mat, np.zeros((a_mat.shape[0],) * 2)]]
    )
    return _dense_step(kkt, -rhs)[:m]


def _dense_step(jac, r: np.ndarray) -> np.ndarray:
    jac = np.asarray(jac, dtype=float)
    if jac.shape[0] == jac.shape[1]:
        try:
            # An ill-conditioned (not singular) Jacobian still gives a usable Newton step;
            # the line search and the final residual check guard the result.
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
                return scipy.linalg.solve(jac, -r, check_finite=True)
        except (scipy.linalg.LinAlgError, ValueError):
            pass
    return scipy.linalg.lstsq(jac, -r)[0]


def solve(
    residual: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    *,
    fixed_point: Callable[[np.ndarray], np.ndarray] | None = None,
    jacobian: Callable[[np.ndarray], object] | None = None,
    tol: float = 1e-10,
    max_iter: int = 50,
    damping: float = 1.0,
    fixed_point_iter: int = 2000,
    switch_tol: float = 1e-6,
    constraints: tuple[object, np.ndarray] | None = None,
    positive: bool = False,
    polish_tol: float | None = None,
    name: str = "system",
) -> tuple[np.ndarray, SolveReport]:
    """Solve ``residual(x) = 0``, optionally starting with a damped fixed-point iteration.

    Parameters
    ----------
    residual : callable, ndarray (m,) -> ndarray (k,)
        The equations; ``k == m`` for a square system (``k > m`` is solved in least squares).
    x0 : ndarray, shape (m,)
        Starting point (not modified).
    fixed_point : callable, ndarray (m,) -> ndarray (m,), optional
        A map whose fixed points solve ``residual``. Iterated as
        ``x <- (1 - damping) x + damping F(x)`` until ``max|F(x) - x| <= switch_tol``, until
        ``residual`` reaches ``tol``, or for ``fixed_point_iter`` steps.
    jacobian : callable, ndarray (m,) -> ndarray or scipy.sparse matrix (k, m), optional
        Jacobian of ``residual``; default: forward differences (at most
        ``FD_MAX_UNKNOWNS`` unknowns).
    tol : float
        Convergence criterion on ``max|residual(x)|``.
    max_iter : int
        Maximum number of Newton iterations.
    damping : float
        Mixing weight of the fixed-point map, in (0, 1].
    fixed_point_iter : int
        Maximum number of fixed-point iterations.
    switch_tol : float
        Fixed-point step size at which Newton takes over.
    constraints : (A, b), optional
        Linear equality constraints ``A x = b`` (``A``: ndarray or scipy sparse, shape
        (c, m), full row rank) that hold at the solution, e.g. normalisation and
        consistency conditions. Their violation counts in the residual, and each Newton
        step solves the bordered system ``[[J, A^T], [A, 0]] [dx, mu] = [-r, b - A x]``;
        when ``residual`` keeps the constrained set invariant, ``mu`` is zero and this is
        Newton on the constrained manifold, with ``residual`` square and singular there.
    positive : bool
        The unknowns are positive (probabilities): Newton steps are shortened so that no
        component loses more than 90% of its value (``x0`` must then be positive).
    polish_tol : float, optional
        Newton goes on below ``tol`` towards ``polish_tol`` while the residual still
        decreases (cheap: convergence is quadratic there); success is judged by ``tol``, so
        a round-off floor between the two is not an error.
    name : str
        Name of the system in the report and in error messages.

    Returns
    -------
    x : ndarray, shape (m,)
        The solution, with ``max|residual(x)| <= tol``.
    report : SolveReport
        How the solve went (residual, iterations of each phase, wall time).

    Raises
    ------
    ConvergenceError
        If ``max|residual(x)| > tol`` after all iterations (message: residual and iterations).
    ParameterError
        An option out of its range, ``x0`` not a finite 1-d array,
        or more than ``FD_MAX_UNKNOWNS`` unknowns without ``jacobian``.

    Examples
    --------
    >>> x, rep = solve(lambda x: x**2 - 2.0, np.array([1.0]), tol=1e-14)
    >>> bool(abs(x[0] - 2**0.5) < 1e-12), rep.converged
    (True, True)
    """
    x = _check_options(x0, damping, tol, max_iter, fixed_point_iter, switch_tol, polish_tol)
    if jacobian is None and x.size > FD_MAX_UNKNOWNS:
        raise ParameterError(
            f"x0: the finite-difference Jacobian is limited to {FD_MAX_UNKNOWNS} unknowns, "
            f"got {x.size}; pass jacobian="
        )
    start = time.perf_counter()
    n_fp = 0
    n_newton = 0

    def report(res: float) -> SolveReport:
        return SolveReport(
            residual=res,
            iterations=n_fp + n_newton,
            seconds=time.perf_counter() - start,
            converged=res <= tol,
            fixed_point_iterations=n_fp,
            newton_iterations=n_newton,
            name=name,
        )

    if constraints is not None:
        a_mat, b_vec = constraints
        b_vec = np.asarray(b_vec, dtype=float)

        def total(xv):
            return np.concatenate((np.asarray(residual(xv), dtype=float), a_mat @ xv - b_vec))
    else:
        a_mat = None

        def total(xv):
            return np.asarray(residual(xv), dtype=float)

    r = total(x)
    res = _norm(r)
    if fixed_point is not None and res > tol:
        while n_fp < fixed_point_iter:
            fx = np.asarray(fixed_point(x), dtype=float)
            step = _norm(fx - x)
            if not np.isfinite(step):
                break
            x = x + damping * (fx - x)
            n_fp += 1
            if step <= switch_tol:
                break
        r = total(x)
        res = _norm(r)

    # A non-finite residual (res == inf) cannot be repaired by Newton: report it.
    goal = tol if polish_tol is None else min(tol, polish_tol)
    while goal < res < np.inf and n_newton < max_iter:
        m = r.size if a_mat is None else r.size - a_mat.shape[0]
        jac = jacobian(x) if jacobian is not None else _fd_jacobian(residual, x, r[:m])
        try:
            if a_mat is None:
                dx = np.asarray(_newton_step(jac, r), dtype=float)
            else:
                dx = _bordered_step(jac, a_mat, r[:m], r[m:])
        except (ValueError, np.linalg.LinAlgError, scipy.sparse.linalg.MatrixRankWarning):
            break
        if not np.all(np.isfinite(dx)):
            break
        n_newton += 1
        # Backtracking on the max-norm: accept the full step when it helps, else halve. A
        # quadratic Newton step near the root always passes at lam = 1.
        lam = 1.0
        if positive:
            # Fraction to the boundary: no component may lose more than 90% in one step, so
            # iterates stay positive and do not jump onto solutions with zero components.
            shrink = dx < 0
            if np.any(shrink):
                lam = min(1.0, 0.9 * float(np.min(x[shrink] / -dx[shrink])))
        while True:
            x_new = x + lam * dx
            r_new = total(x_new)
            res_new = _norm(r_new)
            if res_new < res or lam < 1e-4 or res <= tol:
                break  # (below tol only full steps that still help are polishing)
            lam *= 0.5
        if res_new >= res and (lam < 1e-4 or res <= tol):
            # No descent even with tiny steps: at the round-off floor or stuck.
            break
        x, r, res = x_new, r_new, res_new

    rep = report(res)
    if not rep.converged:
        raise ConvergenceError(
            f"{name}: solver did not converge: residual {res:.3e} > tol {tol:.1e} after "
            f"{n_fp} fixed-point and {n_newton} Newton iterations",
            rep,
        )
    return x, rep
