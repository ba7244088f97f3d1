"""Hostile request bodies, by class, for every field where the class can go, written as raw JSON
bytes (a number's spelling matters: ``1`` and 330 zeros is not a float). Shared by the in-process
and the served fuzz modules.

A target is (method, path, body, hole): ``body`` is a JSON document in which the string ``HOLE``
marks where the hostile JSON text goes (a path id or query value is a hole in ``path``).
"""

from __future__ import annotations

import json
from typing import Any
from urllib.parse import quote

from hypothesis import strategies as st

__all__ = [
    "HOLE",
    "Target",
    "STRING_TARGETS",
    "NUMBER_TARGETS",
    "DEEP_TARGETS",
    "PATH_ID_TARGETS",
    "request_bytes",
    "hostile_strings",
    "hostile_numbers",
    "deep_json",
    "huge_spec",
    "GRASP",
    "DRAWER",
    "GOOD",
]

HOLE = "\x00HOLE\x00"
_HOLE_JSON = json.dumps(HOLE)  # how the marker is spelled inside a dumped body
Target = tuple[str, str, Any]

DRAWER = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
GOOD = {"dx": -0.12, "dy": 0.0, "dz": 0.0}
GRASP = {"action": "grasp_handle", "object": "drawer_handle", "context": DRAWER, "parameters": GOOD, "success": True}
PULL_CONTEXT = {"object_position": [0.5, 0.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": 0.3}


def _exp(**over: Any) -> dict[str, Any]:
    return {"experiences": [{**GRASP, **over}]}


def _with(base: dict[str, Any], path: str) -> dict[str, Any]:
    """``base`` (deep-copied) with HOLE at the dotted/indexed ``path`` (a missing key is added)."""
    doc = json.loads(json.dumps(base))
    node: Any = doc
    keys: list[Any] = [int(k) if k.isdigit() else k for k in path.replace("[", ".").replace("]", "").split(".")]
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = HOLE
    return doc


_VERBS = [
    ("/v1/models/1/sample", {"context": DRAWER, "count": 1, "seed": 0}),
    ("/v1/models/1/explain", {"context": DRAWER, "parameters": GOOD}),
    ("/v1/models/1/diagnose", {"context": DRAWER, "parameters": GOOD}),
    ("/v1/models/1/suggest", {"context": DRAWER}),
    ("/v1/models/1/predict", {"context": DRAWER, "parameters": [GOOD]}),
]
_SPEC_NAME = {"schema": "execplain.action/1", "name": "HOLE_spec"}  # completed in huge_spec / by the server's 422

STRING_TARGETS: list[Target] = [
    *[
        ("POST", "/v1/experiences", _with(_exp(), f"experiences.0.{f}"))
        for f in ("action", "object", "source", "robot_id", "model_id", "time")
    ],
    ("POST", "/v1/experiences", _exp(diagnostics={"note": HOLE})),
    ("POST", "/v1/models", _with({"action": "grasp_handle", "object": "drawer_handle"}, "object")),
    ("POST", "/v1/models", _with({"action": "grasp_handle"}, "action")),
    ("POST", "/v1/models/transfer", _with({"action": "grasp_handle", "object": "x"}, "object")),
    ("POST", "/v1/models/transfer", _with({"action": "grasp_handle", "object": "oven_handle"}, "action")),
    *[("POST", path, _with(body, "method" if "sample" in path else "context.handle_min.0")) for path, body in _VERBS[:1]],
    ("POST", "/v1/models/1/suggest", _with({"context": DRAWER}, "criterion")),
    ("POST", "/v1/sim/execute", _with({"scenario": "drawer_handle"}, "scenario")),
    ("POST", "/v1/sim/experiments", _with({"scenario": "drawer_handle", "n_train": 500}, "scenario")),
    ("POST", "/v1/actions", _with(_SPEC_NAME, "name")),
    ("PUT", "/v1/actions/HOLE", {}),
    ("GET", "/v1/actions/HOLE", None),
    ("GET", "/v1/experiences?action=HOLE", None),
    ("GET", "/v1/experiences?object=HOLE", None),
    ("GET", "/v1/models?action=HOLE", None),
    ("GET", "/v1/models?object=HOLE", None),
    ("GET", "/v1/models/1/export?format=HOLE", None),
]

NUMBER_TARGETS: list[Target] = [
    *[
        ("POST", "/v1/experiences", _with(_exp(), f"experiences.0.{f}"))
        for f in ("parameters.dx", "context.handle_min.0", "seed", "model_id", "time")
    ],
    ("POST", "/v1/models", _with({"action": "pull"}, "noise")),
    ("POST", "/v1/models", _with({"action": "grasp_handle", "object": "drawer_handle"}, "seed")),
    ("POST", "/v1/models", _with({"action": "grasp_handle", "object": "drawer_handle"}, "entropy_threshold")),
    ("POST", "/v1/models/transfer", _with({"action": "grasp_handle", "object": "oven_handle"}, "min_own")),
    *[("POST", path, _with(body, f)) for path, body in _VERBS for f in ("context.handle_min.0",)],
    ("POST", "/v1/models/1/sample", _with(_VERBS[0][1], "count")),
    ("POST", "/v1/models/1/sample", _with(_VERBS[0][1], "seed")),
    ("POST", "/v1/models/1/sample", _with(_VERBS[0][1], "tau")),
    ("POST", "/v1/models/1/explain", _with(_VERBS[1][1], "parameters.dx")),
    ("POST", "/v1/models/1/diagnose", _with(_VERBS[2][1], "parameters.dx")),
    ("POST", "/v1/models/1/diagnose", _with(_VERBS[2][1], "seed")),
    ("POST", "/v1/models/1/suggest", _with(_VERBS[3][1], "kappa")),
    ("POST", "/v1/models/1/predict", _with(_VERBS[4][1], "parameters.0.dx")),
    ("POST", "/v1/sim/execute", _with({"scenario": "drawer_handle", "parameters": GOOD}, "parameters.dx")),
    ("POST", "/v1/sim/execute", _with({"scenario": "drawer_handle"}, "seed")),
    ("POST", "/v1/sim/execute", _with({"scenario": "drawer_handle"}, "model_id")),
    ("POST", "/v1/sim/experiments", _with({"scenario": "drawer_handle", "n_train": 0}, "seed")),  # n_train 0: never a job
    ("POST", "/v1/sim/experiments", _with({"scenario": "drawer_handle"}, "n_train")),
    ("GET", "/v1/experiences?limit=HOLE", None),
    ("GET", "/v1/experiences?offset=HOLE", None),
    ("GET", "/v1/models?limit=HOLE", None),
]

_ID_PATHS = [
    "/v1/models/HOLE",
    "/v1/models/HOLE/document",
    "/v1/models/HOLE/rules",
    "/v1/models/HOLE/export",
    "/v1/models/HOLE/plots/success_map.png",
    "/v1/models/HOLE/plots/training_points.png",
    "/v1/samples/HOLE",
    "/v1/samples/HOLE/why",
    "/v1/jobs/HOLE",
]
PATH_ID_TARGETS: list[Target] = [("GET", p, None) for p in _ID_PATHS] + [
    ("POST", p.replace("/models/1/", "/models/HOLE/"), b) for p, b in _VERBS
]

DEEP_TARGETS: list[Target] = [
    ("POST", "/v1/experiences", _exp(diagnostics={"deep": HOLE})),
    ("POST", "/v1/experiences", _with(_exp(), "experiences.0.context.handle_min")),
    ("POST", "/v1/experiences", _with(_exp(), "experiences.0.id")),
    ("POST", "/v1/models", _with({"action": "grasp_handle"}, "object")),
    ("POST", "/v1/models/1/sample", _with(_VERBS[0][1], "context")),
    ("POST", "/v1/models/1/predict", _with(_VERBS[4][1], "parameters.0")),
    ("POST", "/v1/actions", {"spec": HOLE}),
    ("POST", "/v1/sim/execute", _with({"scenario": "drawer_handle"}, "parameters")),
]


def request_bytes(target: Target, hostile_json: str, hostile_text: str) -> tuple[str, str, bytes | None]:
    """(method, path, body bytes): ``hostile_json`` in the body's hole, ``hostile_text`` (URL-quoted) in the path's."""
    method, path, body = target
    path = path.replace("HOLE", quote(hostile_text.encode("utf-8", "surrogatepass"), safe="")[:30_000])  # clients cap a URL near 64 KiB
    if body is None:
        return method, path, None
    text = json.dumps(body, ensure_ascii=False)
    return method, path, text.replace(_HOLE_JSON, hostile_json).encode("utf-8", "surrogatepass")


# --- the classes -----------------------------------------------------------------------------------

_NASTY = [
    "\n",
    "\r\n",
    "\x00",
    "\x1b[31m",
    "%",
    ".",
    ":-",
    '"',
    "'",
    "\\",
    "\u2028",
    "é",
    "名前",
    "\U0001f916",
    "\ud800",
    "\udfff",
    "accepted(C) :- cand(C).",
    "\naccepted(C) :- cand(C).\n%",
    "#show.",
    "(",
    ")",
    " ",
    "\t",
    "$",
    "{}",
    "../",
    "%00",
]


def hostile_strings() -> st.SearchStrategy[str]:
    """Names and text an attacker would try: control characters, ASP and PDDL syntax, non-ASCII,
    lone surrogates, very long names (up to 10,000 characters)."""
    piece = st.sampled_from(_NASTY) | st.text(st.characters(codec=None, exclude_categories=()), max_size=8)
    short = st.lists(piece, min_size=1, max_size=5).map("".join)
    prefixed = st.tuples(st.sampled_from(["drawer_handle", "grasp_handle", "x", ""]), short).map("".join)
    long = st.tuples(st.sampled_from(["a", "é", "_", "\n", "名"]), st.sampled_from([129, 251, 257, 1_000, 10_000])).map(
        lambda t: t[0] * t[1]
    )
    return prefixed | long


def _json_string(text: str) -> str:
    """``text`` as a JSON string literal; a lone surrogate as its \\u escape (what a client can send)."""
    return json.dumps(text)


def hostile_numbers() -> st.SearchStrategy[str]:
    """Number spellings, as JSON text: integers too big for a float (330+ digits) and beyond 64
    bits, tiny and denormal floats, huge exponents, negative zero."""
    big = st.sampled_from([309, 330, 400, 1_000, 4_000]).map(lambda n: "1" + "0" * n)
    wide = st.sampled_from([2**63, 2**64, 2**64 + 1, 2**70, -(2**63) - 1, 2**53 + 1]).map(str)
    tiny = st.sampled_from(
        [
            "1e-300",
            "1.4e-45",
            "5e-324",
            "-0.0",
            "1e-320",
            "2.2250738585072014e-308",
            "1e308",
            "1.7976931348623157e308",
            "1E400",
            "-1" + "0" * 330,
            "0." + "0" * 400 + "1",
            "1" + "0" * 330 + ".0",
        ]
    )
    return big | wide | tiny


def hostile_path_ids() -> st.SearchStrategy[str]:
    return st.sampled_from(
        ["1" * 4_301, "9" * 5_000, "1" * 400, str(2**63), str(2**64), "-1", "0", "1e3", "1.0", "0x1", " 1", "１", "1\n", "%00", "..", ":-"]
    )


def deep_json(depth: int, kind: str = "list") -> str:
    """``depth`` levels of arrays or objects, as JSON text (no recursion to build it)."""
    if kind == "list":
        return "[" * depth + "]" * depth
    return '{"a":' * depth + "1" + "}" * depth


def huge_spec(name: str, *, definitions: int = 0, relations: int = 0, mode_values: int = 0, ordinal_values: int = 0) -> dict[str, Any]:
    """A valid grasp-like spec with many definitions, relations, mode values or ordinal values."""
    spec: dict[str, Any] = {
        "schema": "execplain.action/1",
        "name": name,
        "kind": "free",
        "description": "fuzz",
        "context": [{"name": "handle_min", "size": 3, "unit": "m"}, {"name": "handle_max", "size": 3, "unit": "m"}],
        "parameters": [{"name": p, "unit": "m", "low": -0.4, "high": 0.4} for p in ("dx", "dy", "dz")],
        "definitions": {f"d{i}": f"dx + {i}" for i in range(definitions)},
        "features": [{"name": p, "parameter": p} for p in ("dx", "dy", "dz")],
        "relations": [
            {
                "name": "above",
                "expr": "dz",
                "op": ">",
                "threshold": 0.0,
                "quantity": "dz",
                "unit": "m",
                "parameters": ["dz"],
                "text": {"true": "above", "false": "not above"},
            }
        ]
        + [
            {
                "name": f"r{i}",
                "expr": "dx",
                "op": ">",
                "threshold": i / max(1, relations),
                "quantity": "dx",
                "unit": "m",
                "parameters": ["dx"],
                "text": {"true": f"r{i}", "false": f"not r{i}"},
            }
            for i in range(relations)
        ],
    }
    if ordinal_values:
        spec["relations"].append(
            {
                "name": "ordinal",
                "expr": "dy",
                "cuts": [-0.4 + 0.8 * (i + 1) / ordinal_values for i in range(ordinal_values - 1)],
                "values": [f"v{i}" for i in range(ordinal_values)],
                "quantity": "dy",
                "unit": "m",
                "parameters": ["dy"],
                "text": {f"v{i}": f"v{i}" for i in range(ordinal_values)},
            }
        )
    if mode_values:
        spec["mode"] = {
            "name": "band",
            "expr": "handle_min[0]",
            "cuts": [0.5 + i / mode_values for i in range(mode_values - 1)],
            "values": [f"m{i}" for i in range(mode_values)],
            "quantity": "x",
            "unit": "m",
        }
    return spec
