"""Static checks of a MoveIt config package (one module per file or concern; this module gathers them).

:class:`Context` collects findings (``Diagnostic`` with a registered check id) and records which
stages could run; each ``check_*`` function covers one file or one concern.
"""

from setup_assist.validate.context import Context
from setup_assist.validate.controllers import check_controllers_file
from setup_assist.validate.files import check_files
from setup_assist.validate.kinematics import check_kinematics_file
from setup_assist.validate.model import check_model, check_pose_collisions
from setup_assist.validate.ompl import check_ompl_file
from setup_assist.validate.robot import check_urdf
from setup_assist.validate.srdf_checks import check_srdf_alone

__all__ = [
    "Context",
    "check_controllers_file",
    "check_files",
    "check_kinematics_file",
    "check_model",
    "check_ompl_file",
    "check_pose_collisions",
    "check_srdf_alone",
    "check_urdf",
]
