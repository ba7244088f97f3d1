"""The GP success model F (paper eq. 4-7): zero-mean GP, constant x RBF kernel, on x = g(E).

Hyperparameters (C and the length scales alpha of eq. 5) are optimised by scikit-learn's
GaussianProcessRegressor; prediction runs in numpy on the cached Cholesky factor, so a loaded
model predicts without importing scikit-learn and without refitting anything. A noise term
``noise`` (added to the kernel diagonal) keeps the GP from interpolating the 0/1 labels exactly:
without it std_GP at training points is ~1e-5 and Algorithm 2 never explores. By default the
noise is learned with the other hyperparameters (a WhiteKernel, bounded by NOISE_BOUNDS, by
marginal likelihood); a given ``noise`` is used as a fixed constant instead.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import cho_solve, cholesky
from scipy.linalg.lapack import dtrtrs

from execplain.rules.errors import InputError, ModelFormatError
from execplain.rules.experiences import is_number

__all__ = ["SuccessModel", "fit_success_model", "fit_paper_success_model", "PAPER_F", "DEFAULT_NOISE", "NOISE_BOUNDS", "NOISE_MIN"]

DEFAULT_NOISE: float | None = None  # None: learn the noise term from the data
# The smallest noise a caller may fix: scikit-learn's own default jitter (alpha), which the paper's
# F uses. Below it, repeated experiences (identical rows of X, a singular kernel matrix) leave the
# diagonal within float64 rounding of C (about 1e-16 * C * n): the Cholesky factor fails or is garbage.
NOISE_MIN = 1e-10
# Bounds of the learned noise variance: a repeatable teacher's 0/1 labels drive the optimum to the
# lower bound (1e-4 keeps std_GP at good training points near 0.01, so Algorithm 2 still explores);
# 0.25 is the largest variance of a 0/1 label.
NOISE_BOUNDS = (1e-4, 0.25)
SCREEN_BLOCK = 512  # candidate rows per block in ``screen`` (block x n float32 stays in cache)


def kernel_json(model: Any) -> dict[str, Any]:
    """The kernel and its hyperparameters as both F's (exact and sparse) write them."""
    return {
        "kernel": "constant*rbf",
        "constant": float(model.constant),
        "length_scale": [float(v) for v in model.length_scale],
        "noise": float(model.noise),
        "noise_learned": bool(model.noise_learned),
        "log_marginal_likelihood": float(model.log_marginal_likelihood),
    }


def lower_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """L^-1 B for a lower-triangular L by LAPACK's trtrs; L should be Fortran-ordered (as the
    models store their factors): scipy's solve_triangular copies a C-ordered L on every call,
    most of a small predict's cost (measured: 50 x 50 factor, 15 right-hand sides, 89 -> 16 us)."""
    X, info = dtrtrs(L, B, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"triangular solve failed (LAPACK trtrs info {info})")
    return X


def kernel_rows(points: np.ndarray, length_scale: np.ndarray) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """Cached right-hand sides for RBF kernel rows against ``points`` (n, w): centred,
    length-scaled inputs as [-2 z, 1, |z|^2] (float64) and -1/2 of it (float32), so that one
    matrix product with [a, |a|^2, 1] gives squared distances (``rbf_rows``, ``rbf_rows32``)."""
    centre = points.mean(axis=0)
    inv_ls = 1.0 / length_scale
    Z = (points - centre) / length_scale
    aug = np.ascontiguousarray(np.concatenate([-2.0 * Z, np.ones((Z.shape[0], 1)), (Z * Z).sum(1)[:, None]], axis=1).T)
    return (centre, inv_ls, aug), tuple(v.astype(np.float32) for v in (centre, inv_ls, -0.5 * aug))


def rbf_rows(rows: tuple[np.ndarray, ...], Xs: np.ndarray, constant: float) -> np.ndarray:
    """C exp(-|(x - X_i) / l|^2 / 2) (m, n) from ``kernel_rows``' float64 side."""
    centre, inv_ls, aug = rows
    a = (np.asarray(Xs, dtype=float) - centre) * inv_ls
    sq = np.concatenate([a, (a * a).sum(1)[:, None], np.ones((a.shape[0], 1))], axis=1) @ aug
    np.maximum(sq, 0.0, out=sq)
    sq *= -0.5
    np.exp(sq, out=sq)
    sq *= constant
    return sq


def rbf_rows32(rows32: tuple[np.ndarray, ...], Xs: np.ndarray) -> np.ndarray:
    """exp(-|(x - X_i) / l|^2 / 2) (m, n) in float32, without C (screening), from ``kernel_rows``."""
    centre, inv_ls, aug_h = rows32
    a = (np.asarray(Xs, dtype=np.float32) - centre) * inv_ls
    k = np.concatenate([a, (a * a).sum(1)[:, None], np.ones((a.shape[0], 1), np.float32)], axis=1) @ aug_h
    np.minimum(k, 0.0, out=k)
    np.exp(k, out=k)
    return k


def screen_rows(
    rows32: tuple[np.ndarray, ...], calpha32: np.ndarray, Xs: np.ndarray, constant: float, noise: float
) -> tuple[np.ndarray, np.ndarray]:
    """The float32 mean sum_i C alpha_i k_i at Xs and sqrt(C - k_max^2 / (C + noise)), the std
    given only the most similar point, in cache-sized blocks (``screen`` of both F models)."""
    mean, kmax = screen_mean_rows(rows32, calpha32, Xs, with_kmax=True)
    assert kmax is not None
    kmax *= constant
    return mean, np.sqrt(np.maximum(constant - kmax * kmax / (constant + noise), 0.0))


def screen_mean_rows(
    rows32: tuple[np.ndarray, ...], calpha32: np.ndarray, Xs: np.ndarray, with_kmax: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """The float32 mean sum_i C alpha_i k_i at Xs in cache-sized blocks and, ``with_kmax``, each
    row's largest kernel value (without C): the screen's mean alone where no std is needed
    (guided's stencil), the same numbers as ``screen_rows``' mean."""
    Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
    m = Xs.shape[0]
    if m <= SCREEN_BLOCK:  # one block: the same numbers without the loop's bookkeeping
        k = rbf_rows32(rows32, Xs)
        return (k @ calpha32).astype(np.float64), (k.max(axis=1).astype(np.float64) if with_kmax else None)
    mean = np.empty(m)
    kmax = np.empty(m) if with_kmax else None
    for s in range(0, m, SCREEN_BLOCK):
        k = rbf_rows32(rows32, Xs[s : s + SCREEN_BLOCK])
        if kmax is not None:
            kmax[s : s + SCREEN_BLOCK] = k.max(axis=1)
        mean[s : s + SCREEN_BLOCK] = k @ calpha32
    return mean, kmax


def rbf_mean_gradient(K_alpha: np.ndarray, points: np.ndarray, Xs: np.ndarray, length_scale: np.ndarray) -> np.ndarray:
    """d mean / d x (m, w) from K * alpha (m, n): sum_i alpha_i k(x, X_i) (X_i - x) / l^2."""
    return (K_alpha @ points - K_alpha.sum(1)[:, None] * Xs) / length_scale[None, :] ** 2


@dataclass(frozen=True)
class SuccessModel:
    """A fitted GP: training inputs X (n, w), labels y (n,), kernel C * RBF(length_scale), noise."""

    X: np.ndarray
    y: np.ndarray
    constant: float
    length_scale: np.ndarray
    noise: float
    log_marginal_likelihood: float
    noise_learned: bool = False
    train_mean: np.ndarray = field(init=False, repr=False, compare=False)
    train_std: np.ndarray = field(init=False, repr=False, compare=False)

    kind = "exact"

    def data_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Per feature, the lowest and highest value over the training points (all of them; computed once)."""
        if (cached := getattr(self, "_bounds", None)) is None:
            cached = (self.X.min(axis=0), self.X.max(axis=0))
            object.__setattr__(self, "_bounds", cached)
        return cached

    @property
    def n_train(self) -> int:
        """Experiences F was learned from (all of them are its training points)."""
        return int(self.X.shape[0])

    def add(self, X: np.ndarray, y: np.ndarray) -> "SuccessModel":
        """A new model with (X, y) appended, at the same hyperparameters (no optimisation)."""
        return SuccessModel(
            np.concatenate([self.X, np.asarray(X, dtype=float)]),
            np.concatenate([self.y, np.asarray(y, dtype=float)]),
            self.constant,
            self.length_scale,
            self.noise,
            self.log_marginal_likelihood,
            self.noise_learned,
        )

    def __post_init__(self) -> None:
        rows, rows32 = kernel_rows(self.X, self.length_scale)
        object.__setattr__(self, "_rows", rows)
        object.__setattr__(self, "_rows32", rows32)

        K = self._kernel(self.X)
        K[np.diag_indices_from(K)] += self.noise
        L = np.asfortranarray(cholesky(K, lower=True))
        object.__setattr__(self, "_L", L)
        object.__setattr__(self, "_alpha", cho_solve((L, True), self.y))
        object.__setattr__(self, "_calpha32", (self.constant * self._alpha).astype(np.float32))  # type: ignore[attr-defined]

        mean, std = self.predict(self.X, clip=False)
        object.__setattr__(self, "train_mean", mean)  # F at every training point (Alg. 2, `sample`)
        object.__setattr__(self, "train_std", std)  # std_GP(x_hat), computed once per model

    def _kernel(self, Xs: np.ndarray) -> np.ndarray:
        """k(Xs, X) (m, n): C exp(-|(x - X_i) / l|^2 / 2)."""
        return rbf_rows(self._rows, Xs, self.constant)  # type: ignore[attr-defined]

    def predict(self, Xs: np.ndarray, *, clip: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean (eq. 6) and standard deviation (sqrt of diag eq. 7) at Xs (m, w).

        With ``clip`` the mean is clipped to [0, 1], F's range in Definition 2 (a GP regression
        on 0/1 labels overshoots slightly near dense successes); ``clip=False`` gives eq. (6) as is.
        """
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        Ks = self._kernel(Xs)
        mean = Ks @ self._alpha  # type: ignore[attr-defined]
        if clip:
            mean = np.clip(mean, 0.0, 1.0)
        v = lower_solve(self._L, Ks.T)  # type: ignore[attr-defined]
        var = self.constant - np.einsum("ij,ij->j", v, v)
        return mean, np.sqrt(np.maximum(var, 0.0))

    def predict_mean(self, Xs: np.ndarray) -> np.ndarray:
        """Posterior mean only (no triangular solve): cheap for large batches."""
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        if Xs.shape[0] <= SCREEN_BLOCK:
            return self._kernel(Xs) @ self._alpha  # type: ignore[attr-defined]
        out = np.empty(Xs.shape[0])
        for s in range(0, Xs.shape[0], SCREEN_BLOCK):  # blocks that stay in cache
            out[s : s + SCREEN_BLOCK] = self._kernel(Xs[s : s + SCREEN_BLOCK]) @ self._alpha  # type: ignore[attr-defined]
        return out

    def screen(self, Xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For ranking many candidates cheaply: the posterior mean in float32 (centred inputs: about
        1e-5 from the exact value) and an upper bound of the posterior std from the most similar
        training point alone, sqrt(C - k_max^2 / (C + noise)) (conditioning on more points only
        lowers it)."""
        return screen_rows(self._rows32, self._calpha32, Xs, self.constant, self.noise)  # type: ignore[attr-defined]

    def screen_mean(self, Xs: np.ndarray) -> np.ndarray:
        """``screen``'s float32 mean alone (no std bound: guided's stencil needs only means)."""
        return screen_mean_rows(self._rows32, self._calpha32, Xs)[0]  # type: ignore[attr-defined]

    def mean_gradient(self, Xs: np.ndarray) -> np.ndarray:
        """d mean / d x at Xs (m, w): sum_i alpha_i k(x, X_i) (X_i - x) / l^2 (which way F rises)."""
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        return rbf_mean_gradient(self._kernel(Xs) * self._alpha[None, :], self.X, Xs, self.length_scale)  # type: ignore[attr-defined]

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": "exact",
            **kernel_json(self),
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
            model = cls(
                X,
                y,
                float(d["constant"]),
                ls,
                float(d["noise"]),
                float(d.get("log_marginal_likelihood", float("nan"))),
                bool(d.get("noise_learned", False)),
            )
        except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
            raise ModelFormatError(f"invalid success_model: {exc}", field="success_model") from None
        if X.ndim != 2 or y.shape != (X.shape[0],) or ls.shape != (X.shape[1],) or not np.isfinite(X).all():
            raise ModelFormatError("success_model X, y and length_scale have inconsistent shapes", field="success_model")
        saved = d.get("train_mean")
        if saved is not None and not np.allclose(np.asarray(saved, dtype=float), model.train_mean, rtol=0, atol=1e-9):
            raise ModelFormatError(
                "success_model predictions differ from the saved ones (corrupted data?)", field="success_model.train_mean"
            )
        return model


# the authors' F, as their code fits it: GaussianProcessRegressor(kernel=C(1.0, (0.1, 100)) *
# RBF(1.0, (1e-2, 1e2))) on the raw features, one length scale, scikit-learn's default alpha
PAPER_ALPHA = 1e-10
PAPER_F = {"kernel": "C(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2))", "alpha": PAPER_ALPHA, "length_scales": 1, "standardised": False}


def fit_paper_success_model(X: np.ndarray, y: np.ndarray) -> SuccessModel:
    """The paper's F (the authors' code, :data:`PAPER_F`): one RBF length scale over the raw
    features, constant in [0.1, 100], length scale in [0.01, 100], alpha 1e-10 and one optimiser
    start, so Algorithm 2's spread std_GP(x_hat) is almost zero at a training point, as published.
    execplain's own F (:func:`fit_success_model`) is what ``guided`` uses."""
    # deferred: scikit-learn loads only when F is fitted
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    gpr = GaussianProcessRegressor(kernel=ConstantKernel(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2)), alpha=PAPER_ALPHA, copy_X_train=False)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # bound warnings, as in the authors' runs
            gpr.fit(X, y)
        k = gpr.kernel_
        ls = np.full(X.shape[1], float(k.k2.length_scale))
        return SuccessModel(X, y, float(k.k1.constant_value), ls, PAPER_ALPHA, float(gpr.log_marginal_likelihood_value_), False)
    except np.linalg.LinAlgError:
        raise InputError(
            f"the paper's F cannot be fit: with its alpha of 1e-10 the kernel matrix of these {X.shape[0]} experiences "
            "is not positive definite (repeated experiences); learn execplain's F instead",
            field="paper_gp",
        ) from None


def fit_success_model(
    X: np.ndarray,
    y: np.ndarray,
    *,
    noise: float | None = DEFAULT_NOISE,
    ard: bool = True,
    random_state: int = 0,
    min_length_scale: float = 0.05,
    restarts: int | None = None,
) -> SuccessModel:
    """Optimise C, the RBF length scales and (``noise=None``) the noise on (X, y) with scikit-learn.

    ``ard`` gives one length scale per feature (eq. 5 with a vector alpha), which suits mixed
    units such as metres and seconds; ``ard=False`` is the paper's scalar alpha. Inputs are
    standardised for the fit and length scales are bounded below by ``min_length_scale``
    feature standard deviations, so that sharp 0/1 data cannot collapse F into spikes at the
    training points; the returned length scales are in the features' own units. The noise
    variance is learned within NOISE_BOUNDS unless ``noise`` fixes it. ``restarts`` (default 2
    up to 500 points, else 0) reruns the optimiser from starts drawn with ``random_state``.
    """
    # deferred: scikit-learn loads only when F is fitted
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    if noise is not None and not (is_number(noise) and NOISE_MIN <= noise <= 1e300):  # compared as given: a Python int may not fit a float
        raise InputError(
            f"must be a finite number of at least {NOISE_MIN:g} (scikit-learn's jitter) or None (learned), got "
            f"{noise if isinstance(noise, float) else type(noise).__name__}",
            field="noise",
        )
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    scale = X.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    Z = X / scale
    init = np.ones(X.shape[1]) if ard else 1.0
    kernel: Any = ConstantKernel(1.0, (1e-2, 1e2)) * RBF(length_scale=init, length_scale_bounds=(min_length_scale, 1e3))
    if noise is None:
        kernel = kernel + WhiteKernel(1e-2, NOISE_BOUNDS)
    n_restarts = (2 if X.shape[0] <= 500 else 0) if restarts is None else restarts
    gpr = GaussianProcessRegressor(
        kernel=kernel,
        alpha=1e-10 if noise is None else noise,
        normalize_y=False,
        n_restarts_optimizer=n_restarts,
        random_state=random_state,
        copy_X_train=False,
    )

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # bound warnings for degenerate dimensions (e.g. constant rel_y)
            gpr.fit(Z, y)
        k = gpr.kernel_
        signal = k.k1 if noise is None else k
        level = float(k.k2.noise_level) if noise is None else float(noise)
        ls = np.broadcast_to(np.atleast_1d(signal.k2.length_scale).astype(float), (X.shape[1],)) * scale
        return SuccessModel(X, y, float(signal.k1.constant_value), ls, level, float(gpr.log_marginal_likelihood_value_), noise is None)
    except np.linalg.LinAlgError:
        # F cannot be fit: 422 naming noise (a larger fixed noise is the remedy either way)
        error = InputError
        fixed = f"the fixed noise {float(noise):g}" if noise is not None else "the learned noise"
        raise error(
            f"F cannot be fit: with {fixed} the kernel matrix of these {X.shape[0]} experiences is not positive "
            "definite (repeated or near-identical experiences need more noise); give a larger noise",
            field="noise",
        ) from None
