"""Monte Carlo estimates with error bars.

Every Monte Carlo number in nasch is an :class:`Estimate`: a value and its standard error,
both scalars or arrays of one shape. The standard error comes from independent replicas
(each with its own random stream) or from blocking within a replica; the function that makes
an estimate says which in its docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import ParameterError

__all__ = ["Estimate"]


@dataclass(frozen=True)
class Estimate:
    """A value with its standard error.

    Attributes
    ----------
    value : float or ndarray
    stderr : float or ndarray
        Same shape as ``value``; NaN where it cannot be estimated (a single replica).
    """

    value: float | np.ndarray
    stderr: float | np.ndarray

    def __post_init__(self) -> None:
        if np.shape(self.value) != np.shape(self.stderr):
            raise ParameterError(
                f"value and stderr must have the same shape, got {np.shape(self.value)} "
                f"and {np.shape(self.stderr)}"
            )

    @classmethod
    def from_samples(cls, samples: np.ndarray, axis: int = 0) -> Estimate:
        """Mean and standard error of the mean over independent samples along ``axis``.

        The samples must be statistically independent (replicas, or blocks longer than the
        autocorrelation time); ``stderr = std(ddof=1) / sqrt(n)``.

        Parameters
        ----------
        samples : array_like of float
            At least one sample along ``axis``.
        axis : int, default 0

        Examples
        --------
        >>> Estimate.from_samples([1.0, 2.0, 3.0])
        Estimate(value=2.0, stderr=0.5773502691896258)
        """
        try:
            samples = np.asarray(samples, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(f"samples must be an array of numbers, got {samples!r}") from None
        if isinstance(axis, bool) or not isinstance(axis, int | np.integer):
            raise ParameterError(f"axis must be an integer, got {axis!r}")
        if not -samples.ndim <= axis < samples.ndim:
            raise ParameterError(
                f"axis must be in [{-samples.ndim}, {samples.ndim - 1}] for samples of shape "
                f"{samples.shape}, got {axis}"
            )
        n = samples.shape[axis]
        if n == 0:
            raise ParameterError(f"samples must hold at least one sample along axis {axis}")
        value = samples.mean(axis=axis)
        if n > 1:
            stderr = samples.std(axis=axis, ddof=1) / np.sqrt(n)
        else:
            stderr = np.full_like(value, np.nan)
        if np.ndim(value) == 0:
            return cls(float(value), float(stderr))
        return cls(value, stderr)

    def deviation(self, exact: float | np.ndarray) -> float | np.ndarray:
        """``(value - exact) / stderr``: the distance from an exact value in standard errors."""
        return (np.asarray(self.value) - exact) / np.asarray(self.stderr)

    def to_json(self) -> dict | list:
        """``{"value": ..., "stderr": ...}``, or a list of such for an array estimate."""
        if np.ndim(self.value) == 0:
            return {"value": _num(self.value), "stderr": _num(self.stderr)}
        return [
            {"value": _num(v), "stderr": _num(s)}
            for v, s in zip(np.ravel(self.value), np.ravel(self.stderr), strict=True)
        ]

    def __getitem__(self, index) -> Estimate:
        return Estimate(np.asarray(self.value)[index], np.asarray(self.stderr)[index])


def _num(x: float) -> float | None:
    x = float(x)
    return None if np.isnan(x) else x
