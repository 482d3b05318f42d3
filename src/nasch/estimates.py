"""Monte Carlo estimates with error bars.

Every Monte Carlo number in nasch is an :class:`Estimate`: a value and its standard error,
both scalars or arrays of one shape. The standard error comes from independent replicas
(each with its own random stream) or from blocking within a replica; the function that makes
an estimate says which in its docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

    @classmethod
    def from_samples(cls, samples: np.ndarray, axis: int = 0) -> Estimate:
        """Mean and standard error of the mean over independent samples along ``axis``.

        The samples must be statistically independent (replicas, or blocks longer than the
        autocorrelation time); ``stderr = std(ddof=1) / sqrt(n)``.
        """
        samples = np.asarray(samples, dtype=np.float64)
        n = samples.shape[axis]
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
