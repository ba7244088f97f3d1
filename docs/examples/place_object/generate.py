"""Experiences of place_object from a teacher rule, as JSONL (an example of bringing your own data).

Each experience draws a target region (half-widths 5-10 cm) and offsets (dx, dy) uniformly within
the spec's bounds, adds placement noise (2 mm), and labels it with this example's teacher: the
placement succeeds when the object's footprint (2.5 cm radius) lies inside the region; it is a
severe failure when the object lands more than 5 cm outside (it falls off the table).

    python docs/examples/place_object/generate.py --n 150 --seed 0 > place.jsonl
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

FOOTPRINT_M = 0.025
NOISE_M = 0.002
DRAW_M = 0.10  # offsets drawn within +-10 cm (the spec allows +-15 cm)


def place_experiences(n: int, seed: int = 0) -> list[dict]:
    """n labelled experiences (vectorised over n; the teacher rule is three numpy lines)."""
    rng = np.random.default_rng(seed)
    centre = np.column_stack([rng.uniform(0.4, 0.6, n), rng.uniform(-0.2, 0.2, n)])
    half = rng.uniform(0.05, 0.10, (n, 2))
    offset = rng.uniform(-DRAW_M, DRAW_M, (n, 2))
    landed = offset + rng.normal(0.0, NOISE_M, (n, 2))
    margin = np.min(half - np.abs(landed), axis=1)  # distance of the landing point to the nearest edge
    success = margin >= FOOTPRINT_M
    severe = margin < -0.05
    lo, hi = centre - half, centre + half
    return [
        {
            "action": "place_object",
            "object": "box",
            "source": "sim",
            "seed": seed,
            "context": {"region_min": lo[i].round(4).tolist(), "region_max": hi[i].round(4).tolist()},
            "parameters": {"dx": round(float(offset[i, 0]), 4), "dy": round(float(offset[i, 1]), 4)},
            "success": bool(success[i]),
            "severity": "none" if success[i] else ("severe" if severe[i] else "failure"),
        }
        for i in range(n)
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=150, help="number of experiences (default 150)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    sys.stdout.write("".join(json.dumps(r) + "\n" for r in place_experiences(args.n, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
