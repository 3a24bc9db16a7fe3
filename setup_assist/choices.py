"""Names shared by the library and the CLI, in a module light enough for the argument parser.

The stages import these (``collision``, ``emit``), and so do the commands, without pulling in
the stages themselves when ``setup-assist --help`` builds its parser.
"""

#: Collision geometry modes (``--geometry``): convex hulls, the URDF's meshes, convex pieces.
GEOMETRY_MODES: tuple[str, ...] = ("hull", "mesh", "decomposed")
#: Collision libraries (``--backend``).
BACKENDS: tuple[str, ...] = ("coal", "fcl")
#: ROS 2 distributions the generated files can target (``--ros-distro``).
ROS_DISTROS: tuple[str, ...] = ("humble", "jazzy")
