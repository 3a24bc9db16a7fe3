"""setup_assist: a headless, scriptable replacement for the MoveIt 2 Setup Assistant.

The pipeline, one sub-package per stage::

    model.load_robot()  ->  geometry (convex hulls / decomposition)  ->  collision (ACM)
        ->  emit (SRDF + config package)  ->  runtime / validate
    audit sits beside collision and reuses its sampler and checker.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
