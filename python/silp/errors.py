"""Exceptions raised by silp. Every error from the native module is one of these.

``SilpError`` is the base. Bad input raises a subclass of ``ValueError`` as well, so
code that catches ``ValueError`` keeps working; a missing URDF raises a subclass of
``FileNotFoundError``. An integer argument out of its range (negative, above a ``MAX_*``
bound, ``2**64`` and beyond) is an ``InvalidConfigError`` naming it; an argument of the
wrong type (a float where an integer is asked for, a number where a name is) is Python's
own ``TypeError``, naming the argument.
"""

__all__ = [
    "SilpError",
    "InvalidInputError",
    "NonFiniteError",
    "ShapeError",
    "UnknownNameError",
    "JointLimitError",
    "InvalidConfigError",
    "UrdfError",
    "UrdfNotFoundError",
    "EpisodeOverError",
    "SamplerError",
    "OutputError",
    "PolicyNotFoundError",
    "PolicyFormatError",
    "SafetyFilterError",
]


class SilpError(Exception):
    """Base class of every silp error."""


class InvalidInputError(SilpError, ValueError):
    """An argument has a bad value."""


class NonFiniteError(InvalidInputError):
    """An array holds NaN or infinity."""


class ShapeError(InvalidInputError):
    """An array has the wrong shape or dtype, or an action is out of bounds in strict mode."""


class UnknownNameError(InvalidInputError):
    """A task, strategy or other name is not one of the valid ones (the message lists them)."""


class JointLimitError(InvalidInputError):
    """A joint angle lies outside its limits."""


class InvalidConfigError(InvalidInputError):
    """A setting is out of range."""


class UrdfError(SilpError, ValueError):
    """A URDF is malformed or does not describe a supported robot (the message names the element)."""


class UrdfNotFoundError(SilpError, FileNotFoundError):
    """A URDF file does not exist or cannot be read."""


class EpisodeOverError(SilpError, RuntimeError):
    """``step`` was called before ``reset`` or after the episode ended."""


class SamplerError(SilpError, RuntimeError):
    """The task sampler found no valid episode within its budget of tries."""


class OutputError(SilpError, OSError):
    """Writing an output file failed."""


class PolicyNotFoundError(SilpError, FileNotFoundError):
    """A policy (actor .safetensors) file does not exist or cannot be read."""


class PolicyFormatError(SilpError, ValueError):
    """A policy file is not an actor silp-train wrote (the message names the tensor and the shape expected)."""


class SafetyFilterError(SilpError, RuntimeError):
    """The safety filter's QP solver failed (an infeasible QP uses the documented fallback instead)."""
