"""``python -m setup_assist``."""

from setup_assist.cli import entrypoint

entrypoint()
