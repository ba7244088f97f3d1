"""F at scale: a sparse GP (DTC / VFE predictive) over all experiences through m inducing points.

Above ``EXACT_MAX`` experiences an exact GP costs O(n^3) to fit and O(n^2) to store. Here the
hyperparameters (C, length scales, learned noise) are optimised by scikit-learn on a seeded
random subset (:func:`execplain.reasoning.success.fit_success_model`) and checked on a disjoint one; the
posterior then conditions on *all* n experiences through m inducing points Z (a seeded random
subset of the inputs) by the sufficient statistics S = K_mn K_nm and b = K_mn y, accumulated in
blocks: O(n m^2) time, O(m^2) memory. With A = noise K_mm + S,

    mean(x) = k_m(x)^T A^-1 b,   var(x) = C - k_m^T K_mm^-1 k_m + noise k_m^T A^-1 k_m

(the deterministic training conditional, whose predictive equals Titsias' VFE/SGPR for fixed Z).
New experiences add to S and b exactly (:meth:`SparseSuccessModel.add`). The document stores Z,
S (packed, base64 float64), b and F at Z, never the training points. For Algorithm 2 the x_hat
centres are the inducing points, with F's mean and std there (``train_mean``, ``train_std``).
"""

from __future__ import annotations

import base64
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import cho_solve, cholesky
from scipy.linalg.blas import dsyrk

from execplain.rules.errors import ModelFormatError

from .success import (
    SCREEN_BLOCK,
    SuccessModel,
    fit_success_model,
    kernel_json,
    kernel_rows,
    lower_solve,
    rbf_mean_gradient,
    rbf_rows,
    screen_mean_rows,
    screen_rows,
)

__all__ = [
    "AnySuccessModel",
    "SparseSuccessModel",
    "fit_sparse_success_model",
    "fit_success",
    "success_model_from_json",
    "brier_score",
    "sparse_at",
    "accumulate",
    "EXACT_MAX",
    "N_INDUCING",
    "HYPER_SUBSET",
]

EXACT_MAX = 2_000  # experiences up to which F is the exact GP (the paper's 50 and far beyond)
N_INDUCING = 500  # inducing points of the sparse F (held-out Brier 0.0021 at 100k, as with 800; sample, explain within 2x of n = 50)
HYPER_SUBSET = 600  # points scikit-learn optimises the hyperparameters on (a few seconds on 2 cores)
BLOCK = 4_096  # rows of K_nm per accumulation block (BLOCK x m float64 = 16 MB at m = 500)
JITTER = 1e-8  # relative diagonal jitter of K_mm (inducing points may nearly coincide)


def brier_score(p: np.ndarray, y: np.ndarray) -> float:
    """Mean squared error of success probabilities p against 0/1 labels y."""
    return float(np.mean((np.clip(p, 0.0, 1.0) - y) ** 2))


def _rbf(A: np.ndarray, B: np.ndarray, inv_ls: np.ndarray, constant: float) -> np.ndarray:
    """C exp(-|(a - b) / l|^2 / 2) for all rows of A (p, w) and B (q, w)."""
    a, b = A * inv_ls, B * inv_ls
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * (a @ b.T)
    np.maximum(sq, 0.0, out=sq)
    sq *= -0.5
    np.exp(sq, out=sq)
    sq *= constant
    return sq


def _pack(S: np.ndarray) -> str:
    """The upper triangle of a symmetric matrix as base64 float64 (little endian)."""
    return base64.b64encode(S[np.triu_indices(S.shape[0])].astype("<f8").tobytes()).decode("ascii")


def _unpack(text: str, m: int) -> np.ndarray:
    flat = np.frombuffer(base64.b64decode(text.encode("ascii"), validate=True), dtype="<f8")
    if flat.size != m * (m + 1) // 2:
        raise ValueError(f"packed statistics hold {flat.size} values, expected {m * (m + 1) // 2}")
    S = np.zeros((m, m))
    S[np.triu_indices(m)] = flat
    return S + np.triu(S, 1).T


@dataclass(frozen=True)
class SparseSuccessModel:
    """F as a DTC sparse GP: inducing points Z (m, w), statistics S = K_mn K_nm, b = K_mn y over n_train."""

    Z: np.ndarray
    S: np.ndarray
    b: np.ndarray
    n_train: int
    y_sum: float
    constant: float
    length_scale: np.ndarray
    noise: float
    log_marginal_likelihood: float  # of the hyperparameter subset (scikit-learn)
    noise_learned: bool = True
    fit_info: dict[str, Any] = field(default_factory=dict, compare=False)
    data_low: np.ndarray | None = field(default=None, compare=False)  # per feature, over all n_train rows (None: not known)
    data_high: np.ndarray | None = field(default=None, compare=False)
    train_mean: np.ndarray = field(init=False, repr=False, compare=False)

    kind = "sparse"

    def data_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Per feature, the lowest and highest value over every experience F conditions on (not
        just the inducing points); None for a model saved before they were recorded."""
        return None if self.data_low is None or self.data_high is None else (self.data_low, self.data_high)

    def __post_init__(self) -> None:
        m = self.Z.shape[0]
        inv_ls = 1.0 / self.length_scale
        rows, rows32 = kernel_rows(self.Z, self.length_scale)
        object.__setattr__(self, "_rows", rows)
        object.__setattr__(self, "_rows32", rows32)
        Kmm = _rbf(self.Z, self.Z, inv_ls, self.constant)
        Kmm[np.diag_indices(m)] += JITTER * self.constant
        A = self.noise * Kmm + self.S
        A[np.diag_indices(m)] += JITTER * self.constant * max(self.noise, 1.0)
        La = cholesky(A, lower=True, check_finite=False)
        w = cho_solve((La, True), self.b, check_finite=False)
        object.__setattr__(self, "_Kmm", Kmm)
        object.__setattr__(self, "_Lm_cache", None)
        object.__setattr__(self, "_La", np.asfortranarray(La))
        object.__setattr__(self, "_alpha", w)
        object.__setattr__(self, "_calpha32", (self.constant * w).astype(np.float32))
        object.__setattr__(self, "train_mean", self.predict_mean(self.Z))  # F at the inducing points: Algorithm 2's x_hat
        object.__setattr__(self, "_std", None)

    @property
    def train_std(self) -> np.ndarray:
        """std_GP at the inducing points, computed on first use (an m x m triangular solve; loading needs only the mean)."""
        if self._std is None:  # type: ignore[attr-defined]
            object.__setattr__(self, "_std", self.predict(self.Z, clip=False)[1])
        return self._std  # type: ignore[attr-defined]

    @property
    def _Lm(self) -> np.ndarray:
        """Cholesky factor of K_mm, for the variance only (loading and the mean need just A's)."""
        if self._Lm_cache is None:  # type: ignore[attr-defined]
            object.__setattr__(self, "_Lm_cache", np.asfortranarray(cholesky(self._Kmm, lower=True, check_finite=False)))  # type: ignore[attr-defined]
        return self._Lm_cache  # type: ignore[attr-defined]

    @property
    def X(self) -> np.ndarray:
        """The points Algorithm 2 and ``guided`` centre proposals on: the inducing points."""
        return self.Z

    def _kernel(self, Xs: np.ndarray) -> np.ndarray:
        """k(Xs, Z) (p, m) (as SuccessModel._kernel)."""
        return rbf_rows(self._rows, Xs, self.constant)  # type: ignore[attr-defined]

    def predict(self, Xs: np.ndarray, *, clip: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """DTC posterior mean and (latent) standard deviation at Xs (p, w); ``clip`` as SuccessModel."""
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        Ks = self._kernel(Xs)
        mean = Ks @ self._alpha  # type: ignore[attr-defined]
        if clip:
            mean = np.clip(mean, 0.0, 1.0)
        v1 = lower_solve(self._Lm, Ks.T)
        v2 = lower_solve(self._La, Ks.T)  # type: ignore[attr-defined]
        var = self.constant - np.einsum("ij,ij->j", v1, v1) + self.noise * np.einsum("ij,ij->j", v2, v2)
        return mean, np.sqrt(np.clip(var, 0.0, self.constant))

    def predict_mean(self, Xs: np.ndarray) -> np.ndarray:
        """Posterior mean only, in cache-sized blocks."""
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        out = np.empty(Xs.shape[0])
        for s in range(0, Xs.shape[0], SCREEN_BLOCK):
            out[s : s + SCREEN_BLOCK] = self._kernel(Xs[s : s + SCREEN_BLOCK]) @ self._alpha  # type: ignore[attr-defined]
        return out

    def screen(self, Xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Float32 mean and a cheap std for ranking: the exact GP's single-point bound at the most
        similar inducing point (a heuristic here: DTC's variance is not bounded by it in general;
        the sampler recomputes the chosen candidate's mean exactly)."""
        return screen_rows(self._rows32, self._calpha32, Xs, self.constant, self.noise)  # type: ignore[attr-defined]

    def screen_mean(self, Xs: np.ndarray) -> np.ndarray:
        """``screen``'s float32 mean alone (guided's stencil)."""
        return screen_mean_rows(self._rows32, self._calpha32, Xs)[0]  # type: ignore[attr-defined]

    def mean_gradient(self, Xs: np.ndarray) -> np.ndarray:
        """d mean / d x at Xs (p, w): sum_j w_j k(x, Z_j) (Z_j - x) / l^2."""
        Xs = np.atleast_2d(np.asarray(Xs, dtype=float))
        return rbf_mean_gradient(self._kernel(Xs) * self._alpha[None, :], self.Z, Xs, self.length_scale)  # type: ignore[attr-defined]

    def add(self, X: np.ndarray, y: np.ndarray) -> "SparseSuccessModel":
        """A new model with (X, y) added to the statistics (same Z and hyperparameters): O(len(X) m^2)."""
        S, b = accumulate(self.Z, X, y, self.length_scale, self.constant)
        bounds = self.data_bounds()
        low, high = (
            (None, None)
            if bounds is None or X.shape[0] == 0
            else (np.minimum(bounds[0], X.min(axis=0)), np.maximum(bounds[1], X.max(axis=0)))
        )
        return SparseSuccessModel(
            self.Z,
            self.S + S,
            self.b + b,
            self.n_train + int(X.shape[0]),
            self.y_sum + float(np.sum(y)),
            self.constant,
            self.length_scale,
            self.noise,
            self.log_marginal_likelihood,
            self.noise_learned,
            dict(self.fit_info),
            *((low, high) if low is not None else (self.data_low, self.data_high)),
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": "sparse",
            "approximation": "dtc",
            **kernel_json(self),
            "n_train": int(self.n_train),
            "y_sum": float(self.y_sum),
            "inducing": self.Z.tolist(),
            "statistics": {"Kmn_Knm": _pack(self.S), "Kmn_y": self.b.tolist(), "encoding": "base64 float64 upper triangle, row major"},
            "fit": self.fit_info,
            "train_mean": self.train_mean.tolist(),
            **({} if (bounds := self.data_bounds()) is None else {"data_range": {"low": bounds[0].tolist(), "high": bounds[1].tolist()}}),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> "SparseSuccessModel":
        try:
            Z = np.asarray(d["inducing"], dtype=float)
            if Z.ndim != 2 or not np.isfinite(Z).all():
                raise ValueError("inducing must be a finite (m, w) array")
            b = np.asarray(d["statistics"]["Kmn_y"], dtype=float)
            S = _unpack(d["statistics"]["Kmn_Knm"], Z.shape[0])
            ls = np.asarray(d["length_scale"], dtype=float)
            if b.shape != (Z.shape[0],) or ls.shape != (Z.shape[1],):
                raise ValueError("inducing, Kmn_y and length_scale have inconsistent shapes")
            low = high = None
            if (rng := d.get("data_range")) is not None:  # absent in files written before it was recorded
                low, high = np.asarray(rng["low"], dtype=float), np.asarray(rng["high"], dtype=float)
                if (
                    low.shape != (Z.shape[1],)
                    or high.shape != low.shape
                    or not (np.isfinite(low).all() and np.isfinite(high).all())
                    or (low > high).any()
                ):
                    raise ValueError("data_range must hold finite low <= high per feature")
            model = cls(
                Z,
                S,
                b,
                int(d["n_train"]),
                float(d.get("y_sum", float("nan"))),
                float(d["constant"]),
                ls,
                float(d["noise"]),
                float(d.get("log_marginal_likelihood", float("nan"))),
                bool(d.get("noise_learned", True)),
                dict(d.get("fit") or {}),
                low,
                high,
            )
        except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
            raise ModelFormatError(f"invalid sparse success_model: {exc}", field="success_model") from None
        saved = d.get("train_mean")
        if saved is None or not np.allclose(np.asarray(saved, dtype=float), model.train_mean, rtol=0, atol=1e-7):
            raise ModelFormatError(
                "success_model predictions differ from the saved ones (corrupted data?)", field="success_model.train_mean"
            )
        return model


def accumulate(
    Z: np.ndarray, X: np.ndarray, y: np.ndarray, length_scale: np.ndarray, constant: float, block: int = BLOCK
) -> tuple[np.ndarray, np.ndarray]:
    """S = K_mn K_nm and b = K_mn y over the rows of X, BLOCK rows at a time (memory O(block m + m^2))."""
    m = Z.shape[0]
    S, b = np.zeros((m, m), order="F"), np.zeros(m)
    inv_ls = 1.0 / np.asarray(length_scale, dtype=float)
    for s in range(0, X.shape[0], block):
        K = np.asfortranarray(_rbf(X[s : s + block], Z, inv_ls, constant))
        S = dsyrk(1.0, K, beta=1.0, c=S, trans=1, lower=0, overwrite_c=1)  # upper triangle of S += K^T K (half the flops)
        b += K.T @ y[s : s + block]
    upper = np.triu(S)
    return upper + np.triu(upper, 1).T, b  # exactly symmetric: the document stores one triangle


def fit_sparse_success_model(
    X: np.ndarray,
    y: np.ndarray,
    *,
    noise: float | None = None,
    ard: bool = True,
    random_state: int = 0,
    n_inducing: int = N_INDUCING,
    subset: int = HYPER_SUBSET,
) -> tuple[SparseSuccessModel, np.ndarray]:
    """Hyperparameters on a seeded subset (scikit-learn), checked on a disjoint one; DTC over all rows.

    Returns the model and the indices of the rows that became inducing points (their modes are
    Algorithm 2's ``train_modes``). If the subset GP does worse on the check subset than the
    constant base rate, a second subset is tried with two optimiser restarts and the better kept.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n = X.shape[0]
    rng = np.random.default_rng(random_state)
    order = rng.permutation(n)
    h = min(subset, n // 2)
    fit_idx, check_idx = order[:h], order[h : 2 * h]
    base = brier_score(np.full(check_idx.size, y[fit_idx].mean()), y[check_idx])
    tries = []
    for attempt, idx in enumerate((fit_idx, order[2 * h : 3 * h] if n >= 3 * h else fit_idx)):
        gp = fit_success_model(X[idx], y[idx], noise=noise, ard=ard, random_state=random_state + attempt, restarts=0 if attempt == 0 else 2)
        brier = brier_score(gp.predict_mean(X[check_idx]), y[check_idx])
        tries.append((brier, attempt, gp))
        if brier <= base:
            break
    brier, attempt, gp = min(tries, key=lambda t: (t[0], t[1]))
    m = min(n_inducing, n)
    inducing_idx = np.sort(rng.choice(n, size=m, replace=False))
    Z = X[inducing_idx]
    S, b = accumulate(Z, X, y, gp.length_scale, gp.constant)
    info = {
        "hyperparameter_subset": int(h),
        "check_subset": int(check_idx.size),
        "random_state": int(random_state),
        "attempts": len(tries),
        "check_brier": brier,
        "check_baseline_brier": base,
        "n_at_hyperparameter_fit": int(n),
    }
    model = SparseSuccessModel(
        Z,
        S,
        b,
        n,
        float(y.sum()),
        gp.constant,
        gp.length_scale,
        gp.noise,
        gp.log_marginal_likelihood,
        gp.noise_learned,
        info,
        X.min(axis=0),
        X.max(axis=0),
    )
    return model, inducing_idx


def sparse_at(
    X: np.ndarray,
    y: np.ndarray,
    hyper: SuccessModel | SparseSuccessModel,
    *,
    random_state: int = 0,
    n_inducing: int = N_INDUCING,
    fit_info: dict[str, Any] | None = None,
) -> tuple[SparseSuccessModel, np.ndarray]:
    """A sparse F over (X, y) at the hyperparameters of ``hyper`` (no optimisation): seeded random
    inducing points, DTC statistics over every row. Returns the model and the inducing rows."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    rng = np.random.default_rng(random_state)
    inducing_idx = np.sort(rng.choice(X.shape[0], size=min(n_inducing, X.shape[0]), replace=False))
    S, b = accumulate(X[inducing_idx], X, y, hyper.length_scale, hyper.constant)
    return SparseSuccessModel(
        X[inducing_idx],
        S,
        b,
        X.shape[0],
        float(y.sum()),
        hyper.constant,
        hyper.length_scale,
        hyper.noise,
        hyper.log_marginal_likelihood,
        hyper.noise_learned,
        dict(fit_info or {}),
        X.min(axis=0),
        X.max(axis=0),
    ), inducing_idx


def fit_success(
    X: np.ndarray, y: np.ndarray, *, noise: float | None = None, ard: bool = True, random_state: int = 0, max_exact: int = EXACT_MAX
) -> tuple[SuccessModel | SparseSuccessModel, np.ndarray]:
    """F of the right kind for the data's size: exact up to ``max_exact`` rows, sparse above.

    Returns the model and the row indices Algorithm 2's centres come from (all rows when exact)."""
    n = np.asarray(X).shape[0]
    if n <= max_exact:
        return fit_success_model(X, y, noise=noise, ard=ard, random_state=random_state), np.arange(n)
    return fit_sparse_success_model(X, y, noise=noise, ard=ard, random_state=random_state)


def success_model_from_json(d: dict[str, Any]) -> SuccessModel | SparseSuccessModel:
    """Rebuild F of either kind (``kind`` absent means exact: documents before sparse F)."""
    if not isinstance(d, dict):
        raise ModelFormatError("success_model must be an object", field="success_model")
    kind = d.get("kind", "exact")
    if kind == "exact":
        return SuccessModel.from_json(d)
    if kind == "sparse":
        return SparseSuccessModel.from_json(d)
    raise ModelFormatError(f"unknown success_model kind {kind!r} (exact or sparse)", field="success_model.kind")


AnySuccessModel = SuccessModel | SparseSuccessModel  # what an ExecutionModel's F is
