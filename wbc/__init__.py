"""wbc: whole-body control of differential-drive mobile manipulators, built on Pinocchio."""

from wbc.errors import InvalidInputError, UnknownNameError, WbcError

__version__ = "0.1.0"

__all__ = ["Configuration", "InvalidInputError", "Robot", "UnknownNameError", "WbcError",
           "__version__", "load_robot"]


def __getattr__(name: str):
    # Lazy import keeps `import wbc` cheap (Pinocchio loads only when a robot is asked for).
    if name in {"load_robot", "Robot"}:
        from wbc import robot

        return getattr(robot, name)
    if name == "Configuration":
        from wbc.configuration import Configuration

        return Configuration
    raise AttributeError(f"module 'wbc' has no attribute {name!r}")
