"""Several channels at once: N single-channel designs stepped together at one rate.

Each channel is the paper's single-output law with its own adaptive element (a whole
:class:`aofc_rt.Controller`, or the NumPy reference's); the coupling between the axes is part of each
channel's Δ. A channel's bad sample, its engagement and its status are its own: the other channels
see none of it, and every channel gives the bits it gives alone.
"""
from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from .design import Design, _channels

__all__ = ["MultiController"]


def _controller(design: Design, backend: str):
    if backend == "cpp":
        from ._core import Controller
        return Controller(design)
    if backend == "reference":
        from .reference import Controller as ReferenceController
        return ReferenceController(design)
    raise ValueError(f"backend: must be 'cpp' or 'reference', got {backend!r}")


class MultiController:
    """N channels stepped together: ``step(y_com[N], y[N], ybar) -> u[N]``.

    ``designs``: one :class:`aofc_rt.design.Design` per channel, all of one ``dt``; ``backend``:
    ``"cpp"`` (the C++ core, one ``Controller`` per channel) or ``"reference"`` (the NumPy twin: the
    same bits). ``ybar`` holds one entry per channel: its ȳ as a sequence of ``design.n_ybar``
    numbers (or one number when that is 1; anything, or an empty sequence, when it is 0).

    Examples
    --------
    >>> from aofc_rt import MultiController, r50
    >>> d = r50.paper_design()
    >>> mc = MultiController([d, d])
    >>> u = mc.step([0.1, -0.1], [0.0, 0.0], [[0.0], [0.0]])
    >>> u.shape, bool(u[0] == -u[1]), mc.status()
    ((2,), True, (0, 0))
    """

    def __init__(self, designs: Sequence[Design], backend: str = "cpp"):
        designs = _channels(designs)
        self.designs: tuple[Design, ...] = designs
        self.backend = backend
        self.dt: float = designs[0].dt
        self.channels: list[Any] = [_controller(d, backend) for d in designs]

    @property
    def n(self) -> int:
        """The number of channels."""
        return len(self.channels)

    def __reduce__(self):
        return (_restore, (self.designs, self.backend, self.state()))

    def _vector(self, name: str, v) -> list[Any]:
        a = list(v) if isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, str) else None
        if a is None or len(a) != self.n:
            got = f"{len(a)} values" if a is not None else repr(v)
            raise ValueError(f"{name}: must have one value per channel ({self.n}), got {got}")
        return a

    def _ybar(self, ybar) -> list[Any]:
        rows = self._vector("ybar", ybar)
        out = []
        for i, (row, d) in enumerate(zip(rows, self.designs)):
            vals = [row] if isinstance(row, numbers.Real) else (list(row) if row is not None else [])
            if len(vals) != d.n_ybar:
                raise ValueError(f"ybar[{i}]: has {len(vals)} values, channel {i} measures n_ybar = {d.n_ybar}")
            out.append(vals)
        return out

    def step(self, y_com, y, ybar) -> np.ndarray:
        """One sample of every channel, in channel order: u[N] (each as its ``Controller.step``).

        The inputs are checked as a whole first (their counts, naming the channel), so a malformed
        call steps no channel; a bad sample within a channel is that channel's (held, its status).
        """
        y_com, y, ybar = self._vector("y_com", y_com), self._vector("y", y), self._ybar(ybar)
        return np.array([c.step(a, b, yb) for c, a, b, yb in zip(self.channels, y_com, y, ybar)])

    def step_many(self, y_com, y, ybar) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step` over a stream: ``y_com``, ``y`` of shape (n, N), ``ybar`` one (n, n_ybar_i) array
        per channel -> (u (n, N), status (n, N)); each channel through its own ``step_many``."""
        y_com, y = np.asarray(y_com, dtype=np.float64), np.asarray(y, dtype=np.float64)
        for name, a in (("y_com", y_com), ("y", y)):
            if a.ndim != 2 or a.shape[1] != self.n:
                raise ValueError(f"{name}: must have shape (n, {self.n}), got {a.shape}")
        if y.shape != y_com.shape:
            raise ValueError(f"y: must have y_com's shape {y_com.shape}, got {y.shape}")
        rows = self._vector("ybar", ybar)
        n = y_com.shape[0]
        bars = []
        for i, (raw, d) in enumerate(zip(rows, self.designs)):
            b = np.asarray(raw, dtype=np.float64) if d.n_ybar else np.zeros((n, 0))
            if b.shape == (n,) and d.n_ybar == 1:
                b = b.reshape(n, 1)
            if b.shape != (n, d.n_ybar):
                raise ValueError(f"ybar[{i}]: must have shape ({n}, {d.n_ybar}), got {b.shape}")
            bars.append(b)
        u, status = np.empty((n, self.n)), np.empty((n, self.n), dtype=np.uint32)
        for i, c in enumerate(self.channels):
            u[:, i], status[:, i] = c.step_many(y_com[:, i], y[:, i], bars[i])
        return u, status

    def engage(self, on: bool, channel: int | None = None) -> None:
        """Engage or disengage the NN of ``channel`` (every channel when None)."""
        for c in self._which(channel):
            c.engage(on)

    def reset(self, channel: int | None = None) -> None:
        for c in self._which(channel):
            c.reset()

    def _which(self, channel: int | None) -> list[Any]:
        if channel is None:
            return self.channels
        if isinstance(channel, bool) or not isinstance(channel, numbers.Integral) or not 0 <= channel < self.n:
            raise ValueError(f"channel: must be an index in [0, {self.n}), got {channel!r}")
        return [self.channels[int(channel)]]

    def status(self) -> tuple[int, ...]:
        """Each channel's status bits after its last step (``aofc_rt.Status``)."""
        return tuple(int(c.telemetry()["status"]) for c in self.channels)

    def telemetry(self) -> list[dict]:
        """One telemetry record per channel."""
        return [c.telemetry() for c in self.channels]

    def state(self) -> list[dict]:
        """A checkpoint of every channel: one ``Controller.state()`` per channel."""
        return [c.state() for c in self.channels]

    def set_state(self, states: Sequence[dict]) -> None:
        """Restore :meth:`state`'s checkpoint; a malformed one raises ValueError naming the channel and
        changes no channel."""
        checked = self._vector("states", states)
        probes = []
        for i, (s, d) in enumerate(zip(checked, self.designs)):
            probe = _controller(d, self.backend)         # checked on a spare first: all or nothing
            try:
                probe.set_state(s)
            except (ValueError, TypeError) as exc:
                raise type(exc)(f"states[{i}]: {exc}") from None
            probes.append(probe)
        for c, s in zip(self.channels, checked):
            c.set_state(s)


def _restore(designs, backend, states):
    mc = MultiController(designs, backend)
    mc.set_state(states)
    return mc
