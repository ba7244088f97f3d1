"""The samplers as strategy objects: :class:`Guided` (the default) and :class:`Algorithm2` (the
paper's, ``r_plus`` and, ``verify=False``, ``r_minus``).

A sampler is a small immutable value that validates its own fields (an InputError naming the
field), and owns what differs between the methods: its proposal (where candidates are drawn and
how far they spread), its selection (which verified candidates become samples), the texts that
say why, and its JSON summary. :func:`execplain.reasoning.sample_parameters` runs any of them; a new
sampler is one new class with those methods. :func:`sampler_for` is the one place where the
edges' spellings (``method``, the older ``verify`` flag, guided's options) become a strategy:
the CLI, REST, the simulator and the dashboard (a REST client) all go through it. A sampler
class registers the method names it answers (``methods``) and the edge options it takes
(``options``); ``Method`` (the names the request schema enumerates) must list them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal, get_args

import numpy as np

from execplain.rules.errors import InputError
from execplain.rules.experiences import is_number

from .plan import SPREAD_MAX, SPREAD_MIN
from .ranking import ROBUST_STEP, best_of_groups
from .severity import DEFAULT_MAX_SEVERE_RISK, check_max_severe_risk

if TYPE_CHECKING:
    from .plan import Plan

__all__ = [
    "Sampler",
    "Guided",
    "Algorithm2",
    "Proposal",
    "sampler_for",
    "check_tau",
    "Method",
    "METHODS",
    "DEFAULT_METHOD",
    "TAU_BOUNDS",
    "ROBUST_STEP_BOUNDS",
    "GROUP_SIZE_BOUNDS",
    "GROUP_SIZE",
    "GROUP_KERNEL_BUDGET",
    "F_BELOW_TAU",
    "OUTRANKED",
    "BEYOND_DATA",
    "f_rejection_reason",
    "SPREAD_MIN",
    "SPREAD_MAX",
]

Method = Literal["guided", "r_plus", "r_minus"]
METHODS: tuple[str, ...] = get_args(Method)
DEFAULT_METHOD: Method = "guided"
TAU_BOUNDS = (0.0, 1.0)  # a success probability
ROBUST_STEP_BOUNDS = (0.0, 10.0)  # length scales (each step at most a quarter of the parameter's range)
GROUP_SIZE_BOUNDS = (1, 1024)
GROUP_SIZE = 16  # guided: candidates per returned sample (best of GROUP_SIZE by F) ...
GROUP_KERNEL_BUDGET = 3_000  # ... at most this many kernel terms per sample: best of 16 up to 187 training points, of 3 at 1,000
F_BELOW_TAU = "F below tau"
OUTRANKED = "outranked by a candidate F ranks higher"  # guided's ranking (reasoning.ranking): its robust score by default
BEYOND_DATA = "the range the robot tried"  # guided: "dz above the range the robot tried" (outside every experience F learned from)


def check_tau(tau: Any) -> float:
    """tau, a success probability F must reach, as a float in [0, 1] (an InputError naming tau otherwise)."""
    if not is_number(tau) or not TAU_BOUNDS[0] <= float(tau) <= TAU_BOUNDS[1]:
        raise InputError(f"must be a number within [0, 1], got {tau!r}", field="tau")
    return float(tau)


def f_rejection_reason(mean: float, std: float, tau: float, drivers: tuple[tuple[str, float], ...]) -> str:
    """One line for a candidate F doubts: its mean and std, tau, and what would raise F."""
    move = ", ".join(f"{'increase' if g > 0 else 'decrease'} {name}" for name, g in drivers[:2])
    return f"{F_BELOW_TAU}: F = {mean:.2f} ± {std:.2f} < {tau:g}" + (f" (F rises if you {move})" if move else "")


@dataclass(frozen=True)
class Proposal:
    """Where one context's candidates come from: the centres x_hat (m, w) and the spread of the
    normal draws around each (m, w); per group of ``group`` candidates ``uniform`` are drawn
    uniformly over the free parameters' bounds instead (the rest around a centre).

    For a spec with mixed features the centres and spread are parameters (m, p)
    (``in_parameters``) and ``steps`` (p, w) are guided's robust stencil in feature space (each
    row: one parameter's step moved through the features)."""

    centres: np.ndarray
    spread: np.ndarray
    group: int = 1
    uniform: int = 0
    in_parameters: bool = False
    steps: np.ndarray | None = None


_REGISTRY: dict[str, type["Sampler"]] = {}  # method name -> the strategy class that answers it at the edges


class Sampler(ABC):
    """A sampling strategy: proposal, selection, reasons and summary (frozen dataclasses below).

    A subclass names the methods it answers at the edges (``methods``) and the edge options it
    takes (``options``); :func:`sampler_for` builds it by :meth:`from_edge`."""

    tau: float
    max_severe_risk: float | None = None  # refuse candidates whose predicted severe risk exceeds this (where the model has S)
    methods: ClassVar[tuple[str, ...]] = ()
    options: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in cls.__dict__.get("methods", ()):
            _REGISTRY[name] = cls

    @classmethod
    def from_edge(cls, method: str, tau: float, options: dict[str, Any]) -> "Sampler":
        """The strategy for ``method`` (one of ``methods``) with tau and the given ``options``."""
        return cls(tau, **options)  # type: ignore[call-arg]

    @property
    @abstractmethod
    def method(self) -> Method:
        """The method's name at the edges (``guided``, ``r_plus``, ``r_minus``)."""

    @property
    def verifying(self) -> bool:
        """Whether clingo verifies the context's preconditions at every candidate."""
        return True

    @abstractmethod
    def proposal(self, plan: "Plan", centres: np.ndarray) -> Proposal:
        """The proposal around the training points ``centres`` (indices) for one context."""

    def parameter_proposal(self, plan: "Plan", centres: np.ndarray, P_hat: np.ndarray, J: np.ndarray, ls: np.ndarray) -> Proposal:
        """The proposal in parameter space (mixed features): around P_hat (m, p), the parameters
        whose features in this context equal the centres', with the Jacobian J (m, w, p) and F's
        length scale per parameter ``ls`` (m, p) there. A sampler without one cannot sample such specs."""
        raise InputError(f"sampler {self.method} cannot sample an action whose features mix parameters and context", field="sampler")

    def data_range(self, plan: "Plan") -> tuple[np.ndarray, np.ndarray] | None:
        """The range of the free parameters candidates must keep to beside their bounds (None: none)."""
        return None

    def select(
        self, plan: "Plan", x: np.ndarray, ok: np.ndarray, groups: int, group: int, steps: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """(chosen, below_tau, outranked) among candidates x (n, w) that R and the bounds accept
        (``ok``), in ``groups`` groups of ``group``; the two F masks are None where F does not select.
        ``steps``: the context's robust stencil (mixed features; None: the plan's)."""
        return ok, None, None

    def accepted_reasons(self, mode: str) -> tuple[str, ...]:
        """Why a returned sample was accepted, beyond R's verdict (empty: R's alone)."""
        return ()

    def to_json(self) -> dict[str, Any]:
        """The strategy as the summaries give it: method, tau, the severe-risk bound and guided's options (null otherwise)."""
        return {"method": self.method, "tau": self.tau, "robust_step": None, "within_data": None, "max_severe_risk": self.max_severe_risk}


def _check_bool(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"must be true or false, got {value!r}", field=name)
    return bool(value)


@dataclass(frozen=True)
class Algorithm2(Sampler):
    """The paper's Algorithm 2: x_hat among the training points whose F exceeds tau (the k
    nearest to c for a constrained action), x ~ N(x_hat, std_GP(x_hat)), accepted iff R holds
    (``verify=True``, r_plus) or unchecked (``verify=False``, r_minus)."""

    tau: float = 0.5
    verify: bool = True
    max_severe_risk: float | None = None  # as published: no severity bound unless asked for
    methods: ClassVar[tuple[str, ...]] = ("r_plus", "r_minus")
    options: ClassVar[tuple[str, ...]] = ("max_severe_risk",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", check_tau(self.tau))
        object.__setattr__(self, "verify", _check_bool(self.verify, "verify"))
        object.__setattr__(self, "max_severe_risk", check_max_severe_risk(self.max_severe_risk))

    @classmethod
    def from_edge(cls, method: str, tau: float, options: dict[str, Any]) -> "Sampler":
        return cls(tau, verify=method == "r_plus", **options)

    @property
    def method(self) -> Method:
        return "r_plus" if self.verify else "r_minus"

    @property
    def verifying(self) -> bool:
        return self.verify

    def proposal(self, plan: "Plan", centres: np.ndarray) -> Proposal:
        X_hat = plan.X[centres]
        return Proposal(X_hat, np.repeat(plan.train_std[centres, None], X_hat.shape[1], axis=1))  # sampleGP(F, x_hat) as published

    def parameter_proposal(self, plan: "Plan", centres: np.ndarray, P_hat: np.ndarray, J: np.ndarray, ls: np.ndarray) -> Proposal:
        return Proposal(P_hat, np.repeat(plan.train_std[centres, None], P_hat.shape[1], axis=1), in_parameters=True)


@dataclass(frozen=True)
class Guided(Sampler):
    """F asked at the candidate: per sample, of a group of ``group_size`` verified candidates
    (default 16, fewer down to 3 where F has so many training points that evaluating it
    dominates), the one F ranks best by its worst mean within ``robust_step`` length scales
    (:func:`execplain.reasoning.ranking.robust_score`; 0: F at the candidate alone), if F >= tau there.
    ``max_severe_risk`` (default 0.25; None: no bound) refuses candidates whose severe risk under
    the model's S exceeds it. ``within_data`` keeps candidates to the range the robot tried (per parameter, however narrow;
    the proposal spread is at most half that range, and a constrained action's uniform search
    stays inside it). The proposal spread is in the parameters' own units; for a constrained
    action half of each group searches the free parameters uniformly given c."""

    tau: float = 0.5
    robust_step: float = ROBUST_STEP
    within_data: bool = True
    group_size: int | None = None
    max_severe_risk: float | None = DEFAULT_MAX_SEVERE_RISK
    methods: ClassVar[tuple[str, ...]] = ("guided",)
    options: ClassVar[tuple[str, ...]] = ("robust_step", "within_data", "group_size", "max_severe_risk")

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", check_tau(self.tau))
        object.__setattr__(self, "max_severe_risk", check_max_severe_risk(self.max_severe_risk))
        lo, hi = ROBUST_STEP_BOUNDS
        if not is_number(self.robust_step) or not lo <= float(self.robust_step) <= hi:
            raise InputError(
                f"must be a number of length scales within [{lo:g}, {hi:g}] (each step at most a quarter of the "
                f"parameter's range), got {self.robust_step!r}",
                field="robust_step",
            )
        object.__setattr__(self, "robust_step", float(self.robust_step))
        object.__setattr__(self, "within_data", _check_bool(self.within_data, "within_data"))
        g = self.group_size
        if g is not None and (
            isinstance(g, bool) or not isinstance(g, (int, np.integer)) or not GROUP_SIZE_BOUNDS[0] <= g <= GROUP_SIZE_BOUNDS[1]
        ):
            raise InputError(
                f"must be an integer in [{GROUP_SIZE_BOUNDS[0]}, {GROUP_SIZE_BOUNDS[1]}] or null, got {g!r}", field="group_size"
            )
        if g is not None:
            object.__setattr__(self, "group_size", int(g))

    @property
    def method(self) -> Method:
        return "guided"

    def group(self, n_train: int) -> int:
        """Candidates per sample: ``group_size``, by default 16 up to GROUP_KERNEL_BUDGET kernel terms per sample (at least 3)."""
        if self.group_size is not None:
            return self.group_size
        return min(max(GROUP_KERNEL_BUDGET // max(n_train, 1), 3), GROUP_SIZE)  # np.clip: 10 us on scalars

    def proposal(self, plan: "Plan", centres: np.ndarray) -> Proposal:
        X_hat = plan.X[centres]
        spread = np.zeros_like(X_hat)
        sd = plan.proposal_spread(centres)
        rng = self.data_range(plan)
        if rng is not None:  # draws that mostly land inside the range the robot tried (half its width at most)
            sd = np.minimum(sd, (rng[1] - rng[0])[None, :] / 2.0)
        spread[:, plan.pdims] = sd
        group = self.group(plan.n_train)
        return Proposal(X_hat, spread, group, group // 2 if plan.cdims else 0)  # search the free parameters directly given c

    def parameter_proposal(self, plan: "Plan", centres: np.ndarray, P_hat: np.ndarray, J: np.ndarray, ls: np.ndarray) -> Proposal:
        quarter = plan.width[None, :] / 4.0
        spread = np.minimum(plan.relative_spread[centres, None] * ls, quarter)  # l_j per parameter by the chain rule
        J_mid = J.mean(axis=0)  # (w, p): the stencil's moves through the features, at the centres' mean
        ls_mid = 1.0 / np.sqrt(np.sum((J_mid / plan.success_model.length_scale[:, None]) ** 2, axis=0))
        step = np.minimum(self.robust_step * ls_mid, quarter[0])
        steps = (J_mid * np.where(np.isfinite(step), step, 0.0)[None, :]).T
        group = self.group(plan.n_train)
        return Proposal(P_hat, spread, group, group // 2 if plan.cdims else 0, in_parameters=True, steps=steps)

    def data_range(self, plan: "Plan") -> tuple[np.ndarray, np.ndarray] | None:
        return plan.data_range if self.within_data else None

    def select(
        self, plan: "Plan", x: np.ndarray, ok: np.ndarray, groups: int, group: int, steps: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        steps = plan.robust_steps(self.robust_step, self.within_data) if steps is None else steps
        box = plan.data_box if self.within_data else None
        return best_of_groups(plan.success_model, x, ok, self.tau, groups, group, steps, box)

    def accepted_reasons(self, mode: str) -> tuple[str, ...]:
        step = self.robust_step
        ranking = f"F's worst mean within {step:g} length scales" if step else "F at the candidate"
        data = " within the range the robot tried" if self.within_data else ""
        return (f"guided: clingo verified mode {mode} and F >= tau {self.tau:g} at the sample, the best of its group{data} by {ranking}",)

    def to_json(self) -> dict[str, Any]:
        return {
            "method": "guided",
            "tau": self.tau,
            "robust_step": self.robust_step,
            "within_data": self.within_data,
            "max_severe_risk": self.max_severe_risk,
        }


def sampler_for(
    method: str | None = None,
    *,
    verify: bool | None = None,
    tau: float = 0.5,
    robust_step: float | None = None,
    within_data: bool | None = None,
    group_size: int | None = None,
    max_severe_risk: float | None = None,
) -> Sampler:
    """The strategy the edges' spellings name: ``method`` (``guided``, ``r_plus``, ``r_minus``;
    default guided), else the older ``verify`` flag (true: r_plus, false: r_minus), with tau and
    guided's options and ``max_severe_risk`` (None: the method's default, guided's 0.25, none for
    Algorithm 2). A ``verify`` that contradicts ``method``, or an option
    the method's strategy does not take, is an InputError naming it."""
    if method is not None and method not in _REGISTRY:
        raise InputError(f"must be one of {', '.join(METHODS)}, got {method!r}", field="method")
    if verify is not None:
        verify = _check_bool(verify, "verify")
    if method is None:
        method = DEFAULT_METHOD if verify is None else ("r_plus" if verify else "r_minus")
    cls = _REGISTRY[method]
    given = {
        k: v
        for k, v in (
            ("robust_step", robust_step),
            ("within_data", within_data),
            ("group_size", group_size),
            ("max_severe_risk", max_severe_risk),
        )
        if v is not None
    }
    for name in given:
        if name not in cls.options:
            takers = [m for m, c in _REGISTRY.items() if name in c.options]
            raise InputError(f"applies to method {' or '.join(takers)} only, not {method}", field=name)
    sampler = cls.from_edge(method, tau, given)
    if verify is not None and verify != sampler.verifying:
        raise InputError(f"verify={str(verify).lower()} contradicts method {method!r}", field="verify")
    return sampler


if set(METHODS) != set(_REGISTRY):  # the Literal the schemas enumerate names the registered samplers
    raise AssertionError(f"reasoning.samplers.Method {METHODS} differs from the registered samplers {tuple(_REGISTRY)}")
