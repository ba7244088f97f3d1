"""The light route: ``execplain.client`` (and the ROS 2 node) load no numerical or server library,
so a robot can install the client alone (``pip install execplain``: httpx and the standard library)."""

from __future__ import annotations

import importlib.metadata
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from execplain.client._client import _json_bytes
from execplain.rules.errors import InputError
from execplain.service.cli import FULL_INSTALL_ONLY


def _roots_loaded_by(module: str) -> set[str]:
    code = f"import sys, {module}; print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}})))"
    out = subprocess.run([sys.executable, "-c", code], cwd="/", capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def test_the_client_loads_no_numerical_or_server_library():
    assert _roots_loaded_by("execplain.client") & FULL_INSTALL_ONLY == set()


def test_the_ros_node_loads_only_what_rclpy_needs():
    pytest.importorskip("rclpy")
    pytest.importorskip("execplain_interfaces")
    # numpy comes with rclpy's own messages (service_msgs); nothing else of the full install
    assert _roots_loaded_by("execplain.service.ros.node") & FULL_INSTALL_ONLY <= {"numpy"}


def test_every_distribution_of_the_full_extra_is_recognised_as_missing():
    """Each distribution ``execplain[full]`` adds provides an import name the CLI takes for "needs the full install"."""
    full = [r for r in importlib.metadata.requires("execplain") or [] if re.search(r"extra\s*==\s*['\"]full['\"]", r)]
    dists = {re.split(r"[\s<>=!\[;~]", r, maxsplit=1)[0].lower().replace("_", "-") for r in full}
    provides: dict[str, set[str]] = {d: set() for d in dists}
    for name, owners in importlib.metadata.packages_distributions().items():
        for owner in owners:
            if owner.lower().replace("_", "-") in provides:
                provides[owner.lower().replace("_", "-")].add(name)
    assert len(dists) >= 10
    assert {d for d, names in provides.items() if not names & FULL_INSTALL_ONLY} == set()


def test_request_bodies_carry_arrays_as_lists():
    assert json.loads(_json_bytes({"a": np.array([0.5, 1.0]), "b": np.float64(2.0), "c": [1, 2]})) == {
        "a": [0.5, 1.0],
        "b": 2.0,
        "c": [1, 2],
    }


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), np.float64("nan")])
def test_a_non_finite_number_is_refused_naming_its_field(bad):
    with pytest.raises(InputError) as err:
        _json_bytes({"context": {"handle_min": [0.7, bad, 0.5]}, "count": 3})
    assert err.value.field == "context.handle_min[1]" and "finite" in err.value.message
