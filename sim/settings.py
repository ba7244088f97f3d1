"""What an experiment runs with: one frozen settings object instead of a long argument list.

:func:`execplain.sim.experiment.run_experiment`, :func:`execplain.sim.transfer_experiment.run_transfer_experiment`,
the seed data, the CLI, the REST experiment job and the benches all build an
:class:`ExperimentSettings` and pass it on, as scikit-learn's estimators take their parameters once.
A settings object is checked when it is made: a bad value is an InputError naming its field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from execplain.reasoning.sample import check_seed
from execplain.rules.errors import InputError
from execplain.sim.protocol import ACQUISITIONS
from execplain.sim.runners import check_executor
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.scenarios import world as get_world
from execplain.sim.trials import check_counts

__all__ = ["ExperimentSettings", "ALGORITHM2_F", "MAX_EXPERIMENT_SEED"]

ALGORITHM2_F = ("paper", "execplain")  # the F of the r_minus and r_plus columns
MAX_EXPERIMENT_SEED = 2**32 - 1  # the scenes' and episodes' seed (REST: the same bound)


@dataclass(frozen=True)
class ExperimentSettings:
    """Counts, seed, F's noise, tau, acquisition, learning curve, world and runner of one experiment.

    ``n_train`` training episodes, then ``n_eval`` evaluation scenes per method; ``seed`` seeds every
    scene and episode. ``noise`` None learns F's noise term from the data, a number fixes it; ``tau``
    is Algorithm 2's confidence threshold. ``acquisition`` picks the training executions: ``random``
    (the paper's) or ``active`` (:mod:`execplain.sim.active`, tuned by ``acquisition_settings``).
    ``curve_block`` adds the learning curve (guided after every block of training episodes, on the
    first ``curve_eval`` evaluation scenes, default all). ``world``: a name of sim.scenarios.WORLDS.
    ``algorithm2_f``: the F the r_minus and r_plus columns sample with, ``paper`` (the authors'
    regressor on the paper's features: the published method as published) or ``execplain`` (the
    learned F guided uses). The runner: ``executor`` ``local`` (``workers`` processes) or ``ray``
    (at ``address``, or a local Ray with ``workers`` CPUs); it never changes a result.
    """

    n_train: int = 50
    n_eval: int = 50
    seed: int = 0
    noise: float | None = None
    tau: float = 0.5
    acquisition: str = "random"
    acquisition_settings: Any = None
    curve_block: int | None = None
    curve_eval: int | None = None
    world: str = DEFAULT_WORLD
    algorithm2_f: str = "paper"
    executor: str = "local"
    workers: int = 1
    address: str | None = None

    def __post_init__(self) -> None:
        get_world(self.world)
        if self.acquisition not in ACQUISITIONS:
            raise InputError(f"acquisition must be one of {', '.join(ACQUISITIONS)}, got {self.acquisition!r}", field="acquisition")
        check_seed(self.seed, optional=False, upper=MAX_EXPERIMENT_SEED)
        check_counts(n_train=(self.n_train, 1), n_eval=(self.n_eval, 0), curve_block=(self.curve_block, 0), curve_eval=(self.curve_eval, 1))
        check_executor(self.executor, self.workers, self.address)
        if self.algorithm2_f not in ALGORITHM2_F:
            raise InputError(f"algorithm2_f must be one of {', '.join(ALGORITHM2_F)}, got {self.algorithm2_f!r}", field="algorithm2_f")

    def but(self, **changes: Any) -> ExperimentSettings:
        """A copy with ``changes`` (checked like a new one)."""
        return replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """Every field but ``acquisition_settings`` (an object of its own), for a request or a record."""
        doc = asdict(self)
        doc.pop("acquisition_settings")
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> ExperimentSettings:
        """Settings from a request's fields; unknown keys are an InputError naming the key."""
        names = {f.name for f in fields(cls)}
        for key in doc:
            if key not in names:
                raise InputError(f"no experiment setting is called {key!r}", field=key)
        return cls(**doc)
