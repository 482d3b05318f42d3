"""Where the paper's printed formulas are wrong, evaluated when the report is built.

Each row holds a printed formula, its correction and the independent check that tells them
apart. Every row is a small function that evaluates the printed formula, the corrected one and a
reference computed by another route (an eigenvalue by NumPy, a sum over all ring
configurations, a sum rule, the exact chain of a small ring) at one stated point. The verdict
follows from the numbers: a misprint is a printed value off the reference by more than the
row's tolerance while the corrected value lies within it. Two rows are not misprints: the
two printed vmax = 2 mean-field flows (checked, correct as printed) and the finite-ring COMF
(an approximation that the paper does not call exact; the row gives its distance to the
exact ring).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..exact import exact_stationary
from ..theory import cluster, comf_finite, exact_vmax1, mean_field, pair_probabilities

__all__ = ["MISPRINTS", "Misprint", "evaluate_misprints"]

MISPRINT, CORRECT, NOT_EXACT = "misprint", "correct as printed", "not exact"


@dataclass(frozen=True)
class Misprint:
    """One row of the section: the printed and corrected formulas, the check, three values.

    The three values are at ``point``; ``corrected_value`` is NaN where there is no corrected
    closed form.
    """

    section: str
    quantity: str
    printed: str
    corrected: str
    check: str
    point: str
    printed_value: float = float("nan")
    corrected_value: float = float("nan")
    reference: float = float("nan")
    tolerance: float = float("nan")
    verdict: str = ""

    @property
    def numbers(self) -> str:
        """The three values and the distances to the reference, as text.

        Empty when the reference is not finite (a row that could not be computed).
        """
        if not np.isfinite(self.reference):
            return ""
        parts = [f"printed {self.printed_value:.6g}"]
        if np.isfinite(self.corrected_value):
            parts.append(f"corrected {self.corrected_value:.6g}")
        parts.append(f"reference {self.reference:.6g}")
        off = [f"|printed - ref| = {abs(self.printed_value - self.reference):.2g}"]
        if np.isfinite(self.corrected_value):
            off.append(f"|corrected - ref| = {abs(self.corrected_value - self.reference):.2g}")
        return ", ".join(parts) + "; " + ", ".join(off) + f" (tolerance {self.tolerance:g})"


def _verdict(printed: float, corrected: float, reference: float, tol: float) -> str:
    printed_ok = abs(printed - reference) <= tol
    if not np.isfinite(corrected):
        return CORRECT if printed_ok else NOT_EXACT
    if abs(corrected - reference) > tol:
        return "check fails: the corrected formula is off the reference too"
    return CORRECT if printed_ok else MISPRINT


def _row(printed_value: float, corrected_value: float, reference: float, tol: float,
         **text: str) -> Misprint:  # fmt: skip
    values = (float(printed_value), float(corrected_value), float(reference))
    return Misprint(**text, printed_value=values[0], corrected_value=values[1],
                    reference=values[2], tolerance=tol,
                    verdict=_verdict(*values, tol))  # fmt: skip


def _transfer_matrix(p: float, c: float, z: float) -> tuple[np.ndarray, dict[str, float]]:
    """Return the symmetric 2x2 transfer matrix P~ of Sec. 4.3 at fugacity ``z``, and the pairs."""
    pr = pair_probabilities(p, c)
    rz = np.sqrt(z)
    return np.array([[pr["00"], rz * pr["01"]], [rz * pr["10"], z * pr["11"]]]), pr


def m_xi_sign(p: float = 0.5, c: float = 0.2) -> Misprint:
    """Check ξ from the eigenvalue ratio of P~ against the decay of the occupation chain.

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.2
        Car density.

    Returns
    -------
    Misprint
        The row of Sec. 4.3, tolerance 1e-10.
    """
    z = (1 - c) / c  # the fugacity that gives density c (lambda_+ = 1 - c)
    t, pr = _transfer_matrix(p, c, z)
    lam = np.linalg.eigvalsh(t)
    lam_m, lam_p = sorted(lam, key=abs)
    # Independent route: the occupation numbers form a Markov chain with transition
    # probabilities P(b|a) = P(a,b)/P(a); C(r) ∝ mu^r with mu its second eigenvalue.
    chain = np.array([[pr["00"], pr["01"]], [pr["10"], pr["11"]]]) / np.array([[1 - c], [c]])
    mu = min(np.linalg.eigvals(chain).real, key=abs)
    return _row(1 / np.log(abs(lam_m / lam_p)), 1 / np.log(abs(lam_p / lam_m)),
                -1 / np.log(abs(mu)), 1e-10,
                section="4.3", quantity="correlation length ξ (vmax=1)",
                printed="ξ⁻¹ = ln|λ₋/λ₊|  (negative: |λ₋| ≤ |λ₊|)",
                corrected="ξ⁻¹ = ln|λ₊/λ₋|",
                check="ξ = -1/ln|μ|, μ the second eigenvalue of the occupation Markov chain "
                "P(b|a) = P(a,b)/P(a) of Eq. (2clustsol1)",
                point=f"p = {p:g}, c = {c:g}, z = (1-c)/c")  # fmt: skip


def m_trace_a(p: float = 0.5, c: float = 0.5) -> Misprint:
    """Check λ₊ from the printed A against the largest eigenvalue of P~.

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.5
        Car density.

    Returns
    -------
    Misprint
        The row of Sec. 4.3, tolerance 1e-12.
    """
    z = (1 - c) / c
    t, pr = _transfer_matrix(p, c, z)

    def lam_plus(a: float) -> float:
        return 0.5 * (a + np.sqrt(a * a + 4 * (1 - p) * z * pr["10"] ** 2))

    return _row(lam_plus(pr["00"] + z * pr["10"]), lam_plus(pr["00"] + z * pr["11"]),
                np.linalg.eigvalsh(t).max(), 1e-12,
                section="4.3", quantity="eigenvalue λ₊ of the transfer matrix P~ (vmax=1)",
                printed="λ± = [A ± √(A² + 4qzP(1,0)²)]/2 with A = P(0,0) + zP(1,0)",
                corrected="the same with A = P(0,0) + zP(1,1), the trace of P~",
                check="largest eigenvalue of P~ by NumPy (it equals 1 - c)",
                point=f"p = {p:g}, c = {c:g}, z = (1-c)/c")  # fmt: skip


def _ring_correlation(p: float, c: float, length: int, r: int) -> tuple[float, float, float]:
    """Return ⟨n₁nᵣ⟩ on a ring of ``length`` cells by three routes.

    They are the printed trace formula, the corrected trace formula and the direct sum over
    all 2^length configurations, all at the fugacity that gives density ``c`` in the direct
    sum (solved by bisection on ln z).
    """
    pr = pair_probabilities(p, c)
    confs = np.array(list(itertools.product((0, 1), repeat=length)))
    nxt = np.roll(confs, -1, axis=1)
    pair_w = np.array([[pr["00"], pr["01"]], [pr["10"], pr["11"]]])
    weight = np.prod(pair_w[confs, nxt], axis=1)
    cars = confs.sum(axis=1)
    lo, hi = -30.0, 30.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        w = weight * np.exp(mid * cars)
        lo, hi = (mid, hi) if (w @ confs[:, 0]) / w.sum() < c else (lo, mid)
    z = float(np.exp(0.5 * (lo + hi)))
    w = weight * z**cars
    direct = float(w @ (confs[:, 0] * confs[:, r - 1]) / w.sum())
    t, _ = _transfer_matrix(p, c, z)
    q_mat = np.diag([0.0, 1.0]) @ t  # Q(n1, n2) = n1 P~(n1, n2)
    mp = np.linalg.matrix_power
    norm = np.trace(mp(t, length))
    printed = np.trace(q_mat @ mp(t, r - 1) @ q_mat @ mp(t, length - r + 1)) / norm
    corrected = np.trace(q_mat @ mp(t, r - 2) @ q_mat @ mp(t, length - r)) / norm
    return float(printed), float(corrected), direct


def m_trace_correlation(p: float = 0.5, c: float = 0.3, length: int = 8, r: int = 3) -> Misprint:
    """Check the trace formula for ⟨n₁nᵣ⟩ against the direct sum over ring configurations.

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.3
        Car density (that of the direct sum, by the fugacity).
    length : int, default 8
        Ring length L; the direct sum runs over its 2^L configurations.
    r : int, default 3
        The second cell of the correlation, ``2 <= r <= L``.

    Returns
    -------
    Misprint
        The row of Sec. 4.3, tolerance 1e-10.
    """
    printed, corrected, direct = _ring_correlation(p, c, length, r)
    return _row(printed, corrected, direct, 1e-10,
                section="4.3", quantity="density correlation ⟨n₁nᵣ⟩ on a ring (vmax=1)",
                printed="⟨n₁nᵣ⟩ = Tr(Q P~^(r-1) Q P~^(L-r+1)) / Tr P~^L  (L + 2 factors P~)",
                corrected="⟨n₁nᵣ⟩ = Tr(Q P~^(r-2) Q P~^(L-r)) / Tr P~^L  (each Q carries one P~)",
                check=f"direct sum over all 2^{length} ring configurations of z^N ∏ P(nⱼ,nⱼ₊₁), "
                "z solved on the ring",
                point=f"p = {p:g}, c = {c:g}, L = {length}, r = {r}")  # fmt: skip


def _geometric_sum(ratio: float, power: int = 0) -> float:
    """Return Σ_{n≥1} n^power ratio^(n-1) for power 0 or 1 (|ratio| < 1)."""
    return 1 / (1 - ratio) if power == 0 else 1 / (1 - ratio) ** 2


def m_jam_normalisation(p: float = 0.5, c: float = 0.3) -> Misprint:
    """Check Σₙ Cₙ of the printed 2-cluster jam sizes (vmax=1) against 1.

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.3
        Car density.

    Returns
    -------
    Misprint
        The row of Sec. 4.4, tolerance 1e-12.
    """
    pr = pair_probabilities(p, c)
    a = pr["11"] / c  # P(1|1): the next cell of a car is a car
    n_j = pr["10"] / c  # the printed number of jams, Σ_v P(v|0) = P(1|0)
    printed = (pr["01"] / (1 - c)) * (1 - a) * _geometric_sum(a) / n_j
    corrected = (1 - a) * _geometric_sum(a)  # C_n = P(1|1)^(n-1) P(0|1)
    exact = exact_vmax1(1, p, c).jam_sizes
    return _row(printed, corrected, 1.0, 1e-12,
                section="4.4", quantity="2-cluster jam sizes Cₙ, normalisation (vmax=1)",
                printed="Cₙ = (1/N_J) P(0→1) P(1→1)^(n-1) P(1→0), N_J = P(1→0), where "
                "P(a→b) = P(a,b)/P(a) is the paper's conditional probability (condprob2)",
                corrected="Cₙ = P(1→1)^(n-1) P(1→0) = aⁿ⁻¹(1 - a), a = P(1,1)/c (conditioned "
                "on the empty cell before the jam)",
                check="Σₙ Cₙ = 1; the exact jam sizes (nasch.theory.exact_vmax1) sum to "
                f"{exact.sum():.12g}, c/(1-c) = {c / (1 - c):.6g}",
                point=f"p = {p:g}, c = {c:g}")  # fmt: skip


def _jam_means(pairs: np.ndarray) -> tuple[float, float]:
    """Return the mean jam length of the 2-cluster chain, printed and by the full chain sum.

    The chain has pair probabilities ``pairs[a, b]`` (cell states 0 = empty, v >= 1 a car):
    the printed Cₙ (every car of the jam in state 1) and the full chain sum over the car
    states, each normalised by its own sum.
    """
    marg = pairs.sum(axis=1)
    step = np.divide(pairs, marg[:, None], out=np.zeros_like(pairs), where=marg[:, None] > 0)
    enter, inside, leave = step[0, 1:], step[1:, 1:], step[1:, 0]
    # Full chain: C_n ∝ enter · inside^(n-1) · leave; Σ_n and Σ_n n by the resolvent.
    res = np.linalg.inv(np.eye(inside.shape[0]) - inside)
    total = enter @ res @ leave
    mean = enter @ res @ res @ leave / total
    # Printed: C_1 ∝ Σ_v P(0→v) P(v→0) (as in the chain), C_n ∝ P(0→1) P(1→1)^(n-1) P(1→0)
    # for n >= 2, i.e. state 1 throughout, the rear car too.
    a, one = inside[0, 0], enter @ leave
    tail = enter[0] * leave[0]  # times Σ_{n>=2} a^(n-1) and Σ_{n>=2} n a^(n-1)
    sums = (one + tail * (_geometric_sum(a) - 1), one + tail * (_geometric_sum(a, 1) - 1))
    return float(sums[1] / sums[0]), float(mean)


def m_jam_rear_car(p: float = 0.5, c: float = 0.2) -> Misprint:
    """Check the printed n ≥ 2 jam sizes (vmax=2) against the sum rule for the mean jam length.

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.2
        Car density.

    Returns
    -------
    Misprint
        The row of Sec. 4.4, tolerance 1e-10.
    """
    pairs = np.asarray(cluster(2, p, c, n=2).extra["cluster_probabilities"], dtype=float)
    printed, corrected = _jam_means(pairs)
    # Any translation-invariant measure: mean jam length = cars per cell / jam fronts per cell.
    reference = c / pairs[1:, 0].sum()
    return _row(printed, corrected, reference, 1e-10,
                section="4.4", quantity="2-cluster jam sizes Cₙ, n ≥ 2 (vmax=2), mean jam length",
                printed="Cₙ = (1/N_J) P(0→1) P(1→1)^(n-2) P(1→1) P(1→0): the rear car in state "
                "τ = 1 (P(a→b) = P(a,b)/P(a))",
                corrected="Cₙ ∝ Σ_τ P(0→τ) P(τ→1) P(1→1)^(n-2) P(1→0): the rear car may have "
                "arrived with τ = 1..vmax; every other car of a jam stood still (τ = 1)",
                check="sum rule ⟨n⟩ = c / Σ_τ P(τ,0) (cars per cell over jam fronts per cell), "
                "2-cluster solution of nasch.theory.cluster(n=2); both Cₙ normalised by their "
                "own sum, so the prefactor does not enter",
                point=f"p = {p:g}, c = {c:g}, R2341 cell states")  # fmt: skip


def m_mf_flows(p: float = 0.5, c: float = 0.2) -> Misprint:
    """Check the two printed vmax = 2 mean-field flows against the stationary MF chain.

    Not a misprint: the row's "corrected" value is the other printed form (Sec. 4.1).

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    c : float, default 0.2
        Car density.

    Returns
    -------
    Misprint
        The row of Sec. 3.1, 4.1, tolerance 1e-12.
    """
    d, q = 1 - c, 1 - p
    den = 1 - p * d * d
    c1, c2 = q * (1 - q * d * d) * d * c / den, q * q * d**3 * c / den  # (mf2a)-(mf2c)
    sec31 = c1 + 2 * c2
    sec41 = q * (1 + q * d * d) * d * c / den
    # Not a misprint: the "corrected" column holds the other printed form (Sec. 4.1).
    return _row(sec31, sec41, mean_field(2, p, c).flow, 1e-12,
                section="3.1, 4.1", quantity="mean-field flow (vmax=2)",
                printed="Sec. 3.1: f = c₁ + 2c₂ with the printed solution of (mf2a)-(mf2c)",
                corrected="no correction needed; the value given is the Sec. 4.1 form "
                "f = q(1 + qd²)dc/(1 - pd²), the same expression",
                check="stationary vector of the mean-field velocity chain "
                "(nasch.theory.mean_field, a linear solve)",
                point=f"p = {p:g}, c = {c:g}, d = 1 - c")  # fmt: skip


def m_comf_finite(p: float = 0.5, length: int = 10, cars: int = 3) -> Misprint:
    """Compare the finite-ring COMF (vmax = 1) with the exact chain of the same ring.

    Not a misprint: COMF is an approximation, and the row has no corrected value (NaN); its
    verdict is "correct as printed" or "not exact".

    Parameters
    ----------
    p : float, default 0.5
        Braking probability.
    length : int, default 10
        Ring length L.
    cars : int, default 3
        Number of cars N.

    Returns
    -------
    Misprint
        The row of Sec. 3.3, tolerance 1e-6.
    """
    c = cars / length
    finite = comf_finite(p, c, length=length).flow
    ring = exact_stationary(1, p, length=length, cars=cars).flow
    infinite = exact_vmax1(1, p, c).flow
    return _row(finite, float("nan"), ring, 1e-6,
                section="3.3", quantity="finite-ring COMF flow (vmax=1)",
                printed="Eq. (COMFfinite): (comfv1) with the equations of P_(M-1), P_M replaced "
                "so that (COMFnorm) and (COMFdensity) hold, M = L - N",
                corrected="no closed form: the exact finite-ring result is the stationary "
                "vector of the ring's configuration chain",
                check=f"exact ring flow (nasch.exact.exact_stationary); the infinite-system flow "
                f"Eq. (v1flow) is {infinite:.6g}, so COMFfinite lies between the two",
                point=f"p = {p:g}, L = {length}, N = {cars} (c = {c:g})")  # fmt: skip


#: The rows of the section, in the order of the page.
MISPRINTS: list[Callable[[], Misprint]] = [
    m_xi_sign,
    m_trace_a,
    m_trace_correlation,
    m_jam_normalisation,
    m_jam_rear_car,
    m_mf_flows,
    m_comf_finite,
]


def evaluate_misprints() -> list[Misprint]:
    """Evaluate every row of :data:`MISPRINTS`, in order.

    A row whose computation fails keeps its name (the function's, without ``m_``, as the
    quantity) with the verdict ``"not available: <reason>"``.

    Returns
    -------
    list of Misprint
        One row per function of :data:`MISPRINTS`.
    """
    out = []
    for func in MISPRINTS:
        try:
            out.append(func())
        except Exception as exc:
            name = func.__name__.removeprefix("m_")
            out.append(Misprint("", name, "", "", "", "",
                                verdict=f"not available: {type(exc).__name__}: {exc}"))  # fmt: skip
    return out
