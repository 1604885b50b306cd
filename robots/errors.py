"""The one error of the robots package (its own module, so that every module of the package can
raise it without importing the package)."""


class RobotError(ValueError):
    """A robot name, file or model the suite cannot use."""
