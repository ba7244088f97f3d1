"""The GP success model F (paper eq. 4-7): zero-mean GP, constant x RBF kernel, on x = g(E).

Hyperparameters (C and the length scales alpha of eq. 5) are optimised by scikit-learn's
GaussianProcessRegressor; prediction runs in numpy on the cached Cholesky factor, so a loaded
model predicts without importing scikit-learn and without refitting anything. A noise term
``noise`` (added to the kernel diagonal, sklearn's ``alpha``) keeps the GP from interpolating the
0/1 labels exactly: without it std_GP at training points is ~1e-5 and Algorithm 2 never explores.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular

from rules.errors import ModelFormatError

__all__ = ["SuccessModel", "fit_success_model", "DEFAULT_NOISE"]

DEFAULT_NOISE = 0.02


@dataclass(frozen=True)
class SuccessModel:
    """A fitted GP: training inputs X (n, w), labels y (n,), kernel C * RBF(length_scale), noise."""

    X: np.ndarray
    y: np.ndarray
    constant: float
    length_scale: np.ndarray
    noise: float
    log_marginal_likelihood: float
    train_mean: np.ndarray = field(init=False, repr=False, compare=False)
    train_std: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        K = self._kernel(self.X, self.X)
        K[np.diag_indices_from(K)] += self.noise
        L = cholesky(K, lower=True)
        object.__setattr__(self, "_L", L)
        object.__setattr__(self, "_alpha", cho_solve((L, True), self.y))
        mean, std = self.predict(self.X, clip=False)
        object.__setattr__(self, "train_mean", mean)  # F at every training point (Alg. 2, `sample`)
        object.__setattr__(self, "train_std", std)  # std_GP(x_hat), computed once per model

    def _kernel(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        a, b = A / self.length_scale, B / self.length_scale
        sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
        return self.constant * np.exp(-0.5 * np.maximum(sq, 0.0))

    def predict(self, Xs: np.ndarray, *, clip: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean (eq. 6) and standard deviation (sqrt of diag eq. 7) at Xs (m, w).

        With ``clip`` the mean is clipped to [0, 1], F's range in Definition 2 (a GP regression
        on 0/1 labels overshoots slightly near dense successes); ``clip=False`` gives eq. (6) as is.
        """
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        Ks = self._kernel(Xs, self.X)
        mean = Ks @ self._alpha  # type: ignore[attr-defined]
        if clip:
            mean = np.clip(mean, 0.0, 1.0)
        v = solve_triangular(self._L, Ks.T, lower=True, check_finite=False)  # type: ignore[attr-defined]
        var = self.constant - np.einsum("ij,ij->j", v, v)
        return mean, np.sqrt(np.maximum(var, 0.0))

    def predict_mean(self, Xs: np.ndarray) -> np.ndarray:
        """Posterior mean only (no triangular solve): cheap for large batches."""
        return self._kernel(np.atleast_2d(np.asarray(Xs, dtype=float)), self.X) @ self._alpha  # type: ignore[attr-defined]

    def to_json(self) -> dict[str, Any]:
        return {
            "kernel": "constant*rbf",
            "constant": float(self.constant),
            "length_scale": [float(v) for v in self.length_scale],
            "noise": float(self.noise),
            "log_marginal_likelihood": float(self.log_marginal_likelihood),
            "X": self.X.tolist(),
            "y": self.y.tolist(),
            "train_mean": self.train_mean.tolist(),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> "SuccessModel":
        try:
            X = np.asarray(d["X"], dtype=float)
            y = np.asarray(d["y"], dtype=float)
            ls = np.asarray(d["length_scale"], dtype=float)
            model = cls(X, y, float(d["constant"]), ls, float(d["noise"]), float(d.get("log_marginal_likelihood", float("nan"))))
        except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
            raise ModelFormatError(f"invalid success_model: {exc}", field="success_model") from None
        if X.ndim != 2 or y.shape != (X.shape[0],) or ls.shape != (X.shape[1],) or not np.isfinite(X).all():
            raise ModelFormatError("success_model X, y and length_scale have inconsistent shapes", field="success_model")
        saved = d.get("train_mean")
        if saved is not None and not np.allclose(np.asarray(saved, dtype=float), model.train_mean, rtol=0, atol=1e-9):
            raise ModelFormatError("success_model predictions differ from the saved ones (corrupted data?)", field="success_model.train_mean")
        return model


def fit_success_model(X: np.ndarray, y: np.ndarray, *, noise: float = DEFAULT_NOISE, ard: bool = True,
                      random_state: int = 0, min_length_scale: float = 0.05, restarts: int | None = None) -> SuccessModel:
    """Optimise C and the RBF length scales on (X, y) with scikit-learn and cache the factors.

    ``ard`` gives one length scale per feature (eq. 5 with a vector alpha), which suits mixed
    units such as metres and seconds; ``ard=False`` is the paper's scalar alpha. Inputs are
    standardised for the fit and length scales are bounded below by ``min_length_scale``
    feature standard deviations, so that sharp 0/1 data cannot collapse F into spikes at the
    training points; the returned length scales are in the features' own units. ``restarts``
    (default 2 up to 500 points, else 0) reruns the optimiser from seeded random starts.
    """
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    scale = X.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    Z = X / scale
    init = np.ones(X.shape[1]) if ard else 1.0
    kernel = ConstantKernel(1.0, (1e-2, 1e2)) * RBF(length_scale=init, length_scale_bounds=(min_length_scale, 1e3))
    n_restarts = (2 if X.shape[0] <= 500 else 0) if restarts is None else restarts
    gpr = GaussianProcessRegressor(kernel=kernel, alpha=noise, normalize_y=False, n_restarts_optimizer=n_restarts,
                                   random_state=random_state, copy_X_train=False)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # bound warnings for degenerate dimensions (e.g. constant rel_y)
        gpr.fit(Z, y)
    k = gpr.kernel_
    ls = np.broadcast_to(np.atleast_1d(k.k2.length_scale).astype(float), (X.shape[1],)) * scale
    return SuccessModel(X, y, float(k.k1.constant_value), ls, float(noise), float(gpr.log_marginal_likelihood_value_))
