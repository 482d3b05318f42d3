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
        The estimated value.
    stderr : float or ndarray
        Same shape as ``value``; NaN where it cannot be estimated (a single replica).
    """

    value: float | np.ndarray
    stderr: float | np.ndarray

    def __post_init__(self) -> None:
        """Check that ``value`` and ``stderr`` have the same shape.

        Raises
        ------
        ParameterError
            If their shapes differ.
        """
        if np.shape(self.value) != np.shape(self.stderr):
            raise ParameterError(
                f"value and stderr must have the same shape, got {np.shape(self.value)} "
                f"and {np.shape(self.stderr)}"
            )

    @classmethod
    def from_samples(cls, samples: np.ndarray, axis: int = 0) -> Estimate:
        """Estimate the mean and standard error of the mean over samples along ``axis``.

        The samples must be statistically independent (replicas, or blocks longer than the
        autocorrelation time); ``stderr = std(ddof=1) / sqrt(n)``.

        Parameters
        ----------
        samples : array_like of float
            At least one sample along ``axis``.
        axis : int, default 0
            The axis of the samples.

        Returns
        -------
        Estimate
            The mean, and its standard error (NaN from a single sample); plain floats when
            the mean is a scalar, arrays of the remaining shape otherwise.

        Raises
        ------
        ParameterError
            If ``samples`` is not an array of numbers, ``axis`` is not an integer axis of
            it, or there is no sample along ``axis``.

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
        """Return the distance from an exact value in standard errors.

        Parameters
        ----------
        exact : float or ndarray
            The exact value, broadcast against ``value``.

        Returns
        -------
        float or ndarray
            ``(value - exact) / stderr``.
        """
        return (np.asarray(self.value) - exact) / np.asarray(self.stderr)

    def to_json(self) -> dict | list:
        """Return the estimate as JSON-ready values.

        Returns
        -------
        dict or list of dict
            ``{"value": ..., "stderr": ...}``, or a list of such for an array estimate
            (flattened); a NaN is ``None``.
        """
        if np.ndim(self.value) == 0:
            return {"value": _num(self.value), "stderr": _num(self.stderr)}
        return [
            {"value": _num(v), "stderr": _num(s)}
            for v, s in zip(np.ravel(self.value), np.ravel(self.stderr), strict=True)
        ]

    def __getitem__(self, index) -> Estimate:
        """Return the estimate of the entries ``index`` of an array estimate."""
        return Estimate(np.asarray(self.value)[index], np.asarray(self.stderr)[index])


def _num(x: float) -> float | None:
    x = float(x)
    return None if np.isnan(x) else x
