"""``execplain ros setup``'s pieces that need no ROS: the include-path workaround and the stamp."""

from __future__ import annotations

import sysconfig
from pathlib import Path

import numpy

from execplain.service.ros.build import SOURCE, patch_exports, source_digest

WHEEL_EXPORT = """set_target_properties(std_msgs::std_msgs__rosidl_generator_py PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"
  INTERFACE_LINK_LIBRARIES "std_msgs::std_msgs__rosidl_generator_c"
)
"""


def test_the_wheels_build_machine_include_folders_are_rewritten_once(tmp_path: Path) -> None:
    export = tmp_path / "share" / "std_msgs" / "cmake" / "export_std_msgs__rosidl_generator_pyExport.cmake"
    export.parent.mkdir(parents=True)
    export.write_text(WHEEL_EXPORT)
    assert patch_exports(tmp_path) == [export]
    text = export.read_text()
    assert "/opt/python" not in text
    assert f'"{sysconfig.get_paths()["include"]};{numpy.get_include()}"' in text
    assert 'INTERFACE_LINK_LIBRARIES "std_msgs::std_msgs__rosidl_generator_c"' in text
    assert patch_exports(tmp_path) == []  # idempotent: nothing left to change


def test_the_stamp_changes_with_the_interface_sources(tmp_path: Path) -> None:
    copy = tmp_path / "execplain_interfaces"
    for path in SOURCE.rglob("*"):
        if path.is_file():
            (copy / path.relative_to(SOURCE)).parent.mkdir(parents=True, exist_ok=True)
            (copy / path.relative_to(SOURCE)).write_bytes(path.read_bytes())
    assert source_digest(copy) == source_digest(SOURCE)
    (copy / "msg" / "NamedValues.msg").write_text("string name\nfloat64[] values\nfloat64 extra\n")
    assert source_digest(copy) != source_digest(SOURCE)


def test_every_interface_file_is_listed_in_the_cmake_lists() -> None:
    listed = (SOURCE / "CMakeLists.txt").read_text()
    for path in list((SOURCE / "msg").glob("*.msg")) + list((SOURCE / "srv").glob("*.srv")):
        assert f'"{path.parent.name}/{path.name}"' in listed
