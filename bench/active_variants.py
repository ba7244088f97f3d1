"""Acquisition variants measured in the README and not adopted, for bench_active.py only.

:class:`ResearchSettings` adds to :class:`execplain.reasoning.acquire.AcquisitionSettings` what no
production caller sets: a final exploitation phase (``exploit_from`` > 0: every episode from that
index on is ucb with ``exploit_kappa``), the level straddle seeks (``level``) and the F that
``staged`` waits for (``staged_tau``). ``--set NAME=VALUE`` of the bench selects it for these names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from execplain.reasoning.acquire import STAGED_TAU, STRADDLE_LEVEL, AcquisitionSettings
from execplain.rules.errors import InputError

__all__ = ["ResearchSettings", "RESEARCH_FIELDS"]

RESEARCH_FIELDS = ("exploit_from", "exploit_kappa", "staged_tau", "level")


@dataclass(frozen=True)
class ResearchSettings(AcquisitionSettings):
    exploit_from: int = 0
    exploit_kappa: float = 1.0
    staged_tau: float = STAGED_TAU
    level: float = STRADDLE_LEVEL

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("exploit_kappa", "staged_tau", "level"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise InputError(f"{name} must be a finite number >= 0, got {v!r}", field=name)
        if self.level > 1:
            raise InputError(f"level must be a success probability within [0, 1], got {self.level!r}", field="level")
        if isinstance(self.exploit_from, bool) or not isinstance(self.exploit_from, int) or self.exploit_from < 0:
            raise InputError(f"exploit_from must be an integer >= 0, got {self.exploit_from!r}", field="exploit_from")

    def exploiting(self, episode: int) -> bool:
        return 0 < self.exploit_from <= episode

    def criterion_at(self, episode: int) -> str:
        return "ucb" if self.exploiting(episode) else super().criterion_at(episode)

    def kappa_at(self, episode: int) -> float:
        return self.exploit_kappa if self.exploiting(episode) else self.kappa

    def straddle_level(self) -> float:
        return self.level

    def staged_threshold(self) -> float:
        return self.staged_tau
