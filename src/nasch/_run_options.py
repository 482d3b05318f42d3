"""The options of one Monte Carlo run, validated once, and the random streams they seed.

:func:`nasch.simulate.simulate`, :func:`nasch.open_road.simulate_open_road` and
:func:`nasch.lifetime.free_flow_lifetime` describe a run alike: how long it measures and
how long it warms up, how many independent replicas it runs and how their error bars are
blocked, how often it samples, on how many threads, from which seed, and whether it shows a
progress bar. :class:`RunOptions` holds that description. Each run's keyword signature is a
thin wrapper that builds one with that run's defaults and hands it, with the model's
parameters, to the run itself; :meth:`RunOptions.streams` derives every replica's random
streams from the seed, the one place that does.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._pacing import check_threads
from .params import ParameterError, check_bool, check_int

__all__ = ["RunOptions", "Streams", "check_seed"]


def check_seed(seed: object) -> int | np.random.SeedSequence | None:
    """Return ``seed`` as a run takes it: ``None``, a ``SeedSequence``, or an integer ``>= 0``.

    Parameters
    ----------
    seed : object
        The seed as given.

    Returns
    -------
    int or numpy.random.SeedSequence or None
        ``None`` and a ``SeedSequence`` as they are, an integer as a plain ``int``.

    Raises
    ------
    ParameterError
        If ``seed`` is anything else (a bool, a negative integer, a float).
    """
    if seed is None or isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer or None, got {seed!r}")
    return int(seed)


class Streams(NamedTuple):
    """The random streams of a run's replicas, all spawned from one root.

    Attributes
    ----------
    root : numpy.random.SeedSequence
        The root; its ``entropy`` is the seed a result reports.
    starts : tuple of numpy.random.SeedSequence
        Per replica, the stream that draws its initial configuration (empty when the run
        has no random start).
    lanes : tuple of numpy.random.SeedSequence
        Per replica, the stream that seeds the kernel's generator lanes.
    """

    root: np.random.SeedSequence
    starts: tuple[np.random.SeedSequence, ...]
    lanes: tuple[np.random.SeedSequence, ...]


@dataclass(frozen=True)
class RunOptions:
    """How one Monte Carlo run goes; frozen and validated on construction.

    The defaults are those of :func:`nasch.simulate.simulate` and
    :func:`nasch.open_road.simulate_open_road`; :func:`nasch.lifetime.free_flow_lifetime`
    gives its own ``steps`` and ``replicas`` and uses only those, ``threads`` and ``seed``.

    Parameters
    ----------
    steps : int
        Measured time steps per replica (for a lifetime: the longest run), ``>= 1``.
    warmup : int, optional
        Steps discarded before measuring, ``>= 0``; ``None``: the run's default, which
        depends on the lattice (:meth:`warmup_or`).
    replicas : int
        Independent replicas, each with its own random streams, ``>= 1``.
    sample_every : int
        Steps between two samples of the observables that are not measured every step,
        ``>= 1``.
    blocks : int, optional
        Blocks per replica, in ``[1, steps]``; ``None``: 2 with several replicas (halves for
        the drift check), 10 with one (blocking error bars), at most ``steps``. Held
        resolved.
    threads : int, optional
        Threads for the replicas, ``1 <= threads <= NUMBA_NUM_THREADS``; ``None``: numba's
        current setting.
    seed : int or numpy.random.SeedSequence, optional
        Root of every replica's streams (:meth:`streams`); the same seed gives bit-identical
        results for any ``threads``. ``None``: fresh entropy for each run.
    progress : bool
        Show a progress bar on stderr.
    backend : str
        The engine that runs the replicas, a key of
        :data:`nasch.engine.backend.BACKENDS` (``"cpu"``); checked against that table where
        the run starts, before anything is compiled.

    Examples
    --------
    >>> RunOptions(steps=100, replicas=1).blocks
    10
    >>> RunOptions(steps=100).warmup_or(max(10000, 2 * 300))
    10000
    """

    steps: int = 20000
    warmup: int | None = None
    replicas: int = 4
    sample_every: int = 10
    blocks: int | None = None
    threads: int | None = None
    seed: int | np.random.SeedSequence | None = None
    progress: bool = False
    backend: str = "cpu"

    def __post_init__(self) -> None:
        # blocks' default and bound depend on steps and replicas, so those come first;
        # numpy scalars and integral floats become plain ints once.
        steps = check_int("steps", self.steps, low=1)
        warmup = None if self.warmup is None else check_int("warmup", self.warmup, low=0)
        replicas = check_int("replicas", self.replicas, low=1)
        every = check_int("sample_every", self.sample_every, low=1)
        blocks = min(2 if replicas >= 2 else 10, steps) if self.blocks is None else self.blocks
        checked = {
            "steps": steps,
            "warmup": warmup,
            "replicas": replicas,
            "sample_every": every,
            "blocks": check_int("blocks", blocks, low=1, high=steps),
            "threads": check_threads(self.threads),
            "seed": check_seed(self.seed),
            "progress": check_bool("progress", self.progress),
            "backend": self.backend,
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def warmup_or(self, default: int) -> int:
        """Return the warm-up: ``warmup``, or the run's ``default`` when it is ``None``.

        Parameters
        ----------
        default : int
            The run's default warm-up, which depends on the lattice.

        Returns
        -------
        int
            Steps discarded before measuring.
        """
        return default if self.warmup is None else self.warmup

    def streams(self, *, starts: bool = True) -> Streams:
        """Return every replica's random streams, spawned from the root that ``seed`` gives.

        The root spawns one child per replica. With ``starts`` (a ring drawn at random)
        each child spawns two, the first for the initial configuration and the second for
        the kernel's lanes; without (an open road, which starts empty) the child seeds the
        lanes itself. A ``SeedSequence`` given as ``seed`` is the root itself, so it counts
        the children spawned and a second run from it draws new streams.

        Parameters
        ----------
        starts : bool
            Whether the run draws its initial configurations at random (a ring), so that
            each replica needs a stream for its start.

        Returns
        -------
        Streams
            The root, the start streams (empty without ``starts``) and the lane streams.

        Examples
        --------
        >>> s = RunOptions(replicas=2, seed=1).streams()
        >>> s.root.entropy, len(s.starts), s.lanes[1].spawn_key
        (1, 2, (1, 1))
        """
        if self.seed is None:
            root = np.random.SeedSequence()
        elif isinstance(self.seed, np.random.SeedSequence):
            root = self.seed
        else:
            root = np.random.SeedSequence(self.seed)
        children = root.spawn(self.replicas)
        if not starts:
            return Streams(root, (), tuple(children))
        pairs = [child.spawn(2) for child in children]
        return Streams(root, tuple(s for s, _ in pairs), tuple(k for _, k in pairs))
