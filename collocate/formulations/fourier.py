"""Curves over one gait cycle as a cubic polynomial plus Fourier harmonics (papers 002, 003: cubic + 8 harmonics =
20 coefficients per curve), with their analytic time derivatives, and their least-squares fit to data.

With τ = (t − t0) / T ∈ [0, 1] over the cycle of duration T (s), the basis is
``1, τ, τ², τ³, cos(2πkτ), sin(2πkτ)`` for k = 1 … N; a curve is ``B(t) @ c``, its velocity ``B'(t) @ c`` and
acceleration ``B''(t) @ c`` (per s, per s²).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PolynomialFourier:
    """The basis of one cycle: ``start`` (s), ``duration`` (s), ``harmonics`` N (4 + 2N coefficients)."""

    start: float
    duration: float
    harmonics: int = 8

    @property
    def size(self) -> int:
        return 4 + 2 * self.harmonics

    def matrix(self, times, derivative: int = 0) -> np.ndarray:
        """(len(times), size): the basis (``derivative`` 0), or its first or second time derivative (per s, s²)."""
        tau = (np.asarray(times, float) - self.start) / self.duration
        scale = self.duration ** -derivative
        ones, zeros = np.ones_like(tau), np.zeros_like(tau)
        polynomial = {0: [ones, tau, tau ** 2, tau ** 3], 1: [zeros, ones, 2 * tau, 3 * tau ** 2],
                      2: [zeros, zeros, 2 * ones, 6 * tau]}[derivative]
        columns = list(polynomial)
        for k in range(1, self.harmonics + 1):
            w = 2 * np.pi * k
            c, s = np.cos(w * tau), np.sin(w * tau)
            columns += {0: [c, s], 1: [-w * s, w * c], 2: [-w * w * c, -w * w * s]}[derivative]
        return np.column_stack(columns) * scale

    def fit(self, times, values, weights=None) -> np.ndarray:
        """Least-squares coefficients (size, ncurves) of the columns of ``values`` (len(times), ncurves) at
        ``times``; ``weights`` (len(times), ncurves) of 0/1 leaves out samples per curve (e.g. a foot's swing)."""
        values = np.asarray(values, float).reshape(len(times), -1)
        basis = self.matrix(times)
        if weights is None:
            return np.linalg.lstsq(basis, values, rcond=None)[0]
        weights = np.asarray(weights, float).reshape(values.shape)
        return np.column_stack([np.linalg.lstsq(basis * w[:, None], values[:, j] * w, rcond=None)[0]
                                for j, w in enumerate(weights.T)])
