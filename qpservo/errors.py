"""The exception hierarchy: every error qpservo raises is a `QPServoError`.

Messages say what was expected and what was received, so a caller can fix the input.
"""


class QPServoError(Exception):
    """Root of every qpservo error."""


class InvalidInputError(QPServoError, ValueError):
    """An input (message, observation, argument) has the wrong type, shape or range."""


class DegenerateFeatureError(InvalidInputError):
    """The fingertips coincide in an image: the angle feature is undefined there."""


class InvalidCameraError(QPServoError, ValueError):
    """A camera model is unusable (bad intrinsics, singular pose, point behind it)."""


class InvalidConfigError(QPServoError, ValueError):
    """A configuration file or value is invalid."""


class RobotModelError(QPServoError):
    """A robot description is inconsistent (missing joint, site or frame)."""


class SolverError(QPServoError):
    """The QP solver is unknown or failed."""
