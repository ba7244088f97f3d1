"""Experiences of slide_puck from a teacher rule, as JSONL (an action whose success mixes a parameter and the context).

Each experience puts the mark at one of the given gaps (m) and releases the puck at a speed drawn
around the one that nominally reaches it (the spec assumes a deceleration of 1.5 m/s^2); this
example's teacher slides it with the true deceleration (1.4 m/s^2, so the nominal speed
overshoots by 7% of the gap) and 1% release-speed noise. Success: the puck stops within 3 cm of
the mark; severe: it passes the mark by more than 25 cm (off the table).

    python docs/examples/slide_puck/generate.py --n 80 --gaps 0.3,0.5,0.7,0.9 --seed 0 > slide.jsonl
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

DECELERATION = 1.4  # m/s^2, the teacher's (the spec's nominal slide assumes 1.5)
SPEED_NOISE = 0.01  # relative
TOLERANCE_M = 0.03
SEVERE_M = 0.25


def teacher(gap: np.ndarray, speed: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(success, severe) of releases at ``speed`` (m/s) towards marks ``gap`` (m) away."""
    v = np.asarray(speed, dtype=float) * (1.0 + rng.normal(0.0, SPEED_NOISE, np.shape(speed)))
    miss = v**2 / (2 * DECELERATION) - np.asarray(gap, dtype=float)
    return np.abs(miss) <= TOLERANCE_M, miss > SEVERE_M


def slide_experiences(n: int, gaps: list[float], seed: int = 0) -> list[dict]:
    """n labelled experiences, the gaps taken in turn; speeds nominally 15 cm short to 10 cm past the mark."""
    rng = np.random.default_rng(seed)
    gap = np.asarray(gaps, dtype=float)[np.arange(n) % len(gaps)]
    overshoot = rng.uniform(-0.15, 0.10, n)
    speed = np.sqrt(3.0 * np.maximum(gap + overshoot, 0.0))
    success, severe = teacher(gap, speed, rng)
    return [
        {
            "action": "slide_puck",
            "object": "puck",
            "source": "sim",
            "seed": seed,
            "context": {"gap": float(gap[i])},
            "parameters": {"speed": round(float(speed[i]), 5)},
            "success": bool(success[i]),
            "severity": "none" if success[i] else ("severe" if severe[i] else "failure"),
        }
        for i in range(n)
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=80, help="number of experiences (default 80)")
    parser.add_argument("--gaps", default="0.3,0.5,0.7,0.9", help="the marks' distances, comma-separated (m)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    gaps = [float(g) for g in args.gaps.split(",")]
    sys.stdout.write("".join(json.dumps(r) + "\n" for r in slide_experiences(args.n, gaps, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
