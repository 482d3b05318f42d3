"""The shared solver: converges where it should, raises with the residual where it cannot."""

import numpy as np
import pytest
import scipy.sparse

from nasch.theory._solve import ConvergenceError, SolveReport, solve


def test_scalar_newton_finite_difference():
    x, rep = solve(lambda x: x**2 - 2.0, np.array([1.0]), tol=1e-14, name="sqrt2")
    assert abs(x[0] - np.sqrt(2.0)) < 1e-14
    assert isinstance(rep, SolveReport)
    assert rep.converged and rep.residual <= 1e-10 and rep.newton_iterations >= 1
    assert rep.iterations == rep.fixed_point_iterations + rep.newton_iterations
    assert rep.seconds >= 0.0 and rep.name == "sqrt2"


def test_analytic_dense_and_sparse_jacobian_agree():
    a = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]])
    b = np.array([1.0, 2.0, 3.0])

    def residual(x):
        return a @ x + x**3 - b

    def jac_dense(x):
        return a + np.diag(3 * x**2)

    def jac_sparse(x):
        return scipy.sparse.csr_matrix(jac_dense(x))

    x1, r1 = solve(residual, np.zeros(3), jacobian=jac_dense)
    x2, r2 = solve(residual, np.zeros(3), jacobian=jac_sparse)
    x3, _ = solve(residual, np.zeros(3))
    assert np.max(np.abs(residual(x1))) <= 1e-10
    assert np.allclose(x1, x2, atol=1e-12) and np.allclose(x1, x3, atol=1e-10)
    assert r1.converged and r2.converged


def test_fixed_point_then_newton():
    # x = cos(x): the map converges linearly, Newton finishes the job.
    x, rep = solve(
        lambda x: x - np.cos(x),
        np.array([0.0]),
        fixed_point=np.cos,
        damping=0.7,
        switch_tol=1e-4,
        tol=1e-14,
    )
    assert abs(x[0] - 0.7390851332151607) < 1e-14
    assert rep.fixed_point_iterations > 0 and rep.newton_iterations >= 1


def test_fixed_point_alone_can_converge():
    x, rep = solve(
        lambda x: x - np.cos(x), np.array([0.0]), fixed_point=np.cos, switch_tol=1e-13, tol=1e-10
    )
    assert rep.newton_iterations == 0 and abs(x[0] - 0.7390851332151607) < 1e-10


def test_overdetermined_consistent_system():
    # Two consistent equations for one unknown (a redundant normalisation, say).
    x, rep = solve(lambda x: np.array([x[0] ** 2 - 4.0, 2 * x[0] - 4.0]), np.array([1.0]))
    assert abs(x[0] - 2.0) < 1e-12 and rep.converged


def test_no_root_raises_with_residual_and_iterations():
    with pytest.raises(ConvergenceError, match=r"residual .* after .* Newton iterations") as err:
        solve(lambda x: x**2 + 1.0, np.array([0.5]), max_iter=20, name="noroot")
    assert "noroot" in str(err.value)
    assert not err.value.report.converged and err.value.report.residual >= 1.0
    assert isinstance(err.value, RuntimeError)


def test_nan_residual_raises():
    with pytest.raises(ConvergenceError):
        solve(lambda x: np.full_like(x, np.nan), np.array([0.0]), max_iter=5)


def test_bad_damping():
    with pytest.raises(ValueError, match="damping"):
        solve(lambda x: x, np.array([1.0]), damping=0.0)


def test_x0_not_modified_and_already_converged():
    x0 = np.array([2.0])
    x, rep = solve(lambda x: x - 2.0, x0)
    assert x0[0] == 2.0 and rep.iterations == 0 and x is not x0


def test_singular_sparse_jacobian_raises_convergence_error():
    with pytest.raises(ConvergenceError):
        solve(
            lambda x: np.array([x[0] + x[1] - 1.0, x[0] + x[1] - 2.0]),
            np.zeros(2),
            jacobian=lambda x: scipy.sparse.csr_matrix(np.ones((2, 2))),
        )


def test_linear_constraints_bordered_newton():
    # Stationary distribution of a 3-state Markov chain: residual T x - x is singular
    # (rank 2), the normalisation constraint makes the solution unique.
    t = np.array([[0.5, 0.2, 0.3], [0.25, 0.6, 0.3], [0.25, 0.2, 0.4]])
    a = scipy.sparse.csr_matrix(np.ones((1, 3)))
    x, rep = solve(
        lambda x: t @ x - x,
        np.array([0.2, 0.2, 0.2]),
        jacobian=lambda x: t - np.eye(3),
        constraints=(a, np.array([1.0])),
    )
    w, v = np.linalg.eig(t)
    ref = np.real(v[:, np.argmin(abs(w - 1))])
    assert np.allclose(x, ref / ref.sum(), atol=1e-12)
    assert rep.converged and abs(x.sum() - 1) < 1e-12


def test_polish_goes_below_tol_but_floor_is_not_an_error():
    x, rep = solve(lambda x: x**2 - 2.0, np.array([1.0]), tol=1e-6, polish_tol=1e-15)
    assert rep.residual <= 1e-15 and rep.converged
    # A residual with a noise floor of 1e-9: converged at tol=1e-8, polishing stops quietly.
    x, rep = solve(
        lambda x: x - 1.0 + 1e-9 * np.sin(1e9 * x), np.array([0.0]), tol=1e-8, polish_tol=1e-14
    )
    assert rep.converged and abs(x[0] - 1.0) < 1e-8
