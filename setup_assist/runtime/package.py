"""A MoveIt config package as ``moveit_configs_utils`` reads it: the one import for callers.

Finding the files (:func:`discover_package`, :class:`PackageLayout`) is in :mod:`.layout` (its
steps in :mod:`.discovery`), reading the SRDF through xacro in :mod:`.srdf_source`, and the start
state of joints a request does not set in :mod:`.start_state`; all re-exported here.
"""

from setup_assist.runtime.discovery import sibling_package_paths, split_xacro_args
from setup_assist.runtime.layout import PackageLayout, PackageOptions, discover_package, require_files
from setup_assist.runtime.srdf_source import load_layout_srdf, load_srdf, regeneration_srdf, srdf_text
from setup_assist.runtime.start_state import InitialState, initial_state, ros2_control_initial_values

__all__ = [
    "InitialState",
    "PackageLayout",
    "PackageOptions",
    "discover_package",
    "initial_state",
    "load_layout_srdf",
    "load_srdf",
    "regeneration_srdf",
    "require_files",
    "ros2_control_initial_values",
    "sibling_package_paths",
    "split_xacro_args",
    "srdf_text",
]
