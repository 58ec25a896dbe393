"""User-facing errors.

Every error a user can cause (bad geometry, bad names, singular problems, malformed files)
is raised as a subclass of :class:`UCIError`; the CLI prints its message without a traceback.
"""


class UCIError(Exception):
    """Base class for errors caused by the user's input or model."""


class ModelError(UCIError):
    """The FE model or its reduction is ill-posed (singular, unconstrained, inconsistent)."""


class InterfaceError(UCIError):
    """An interface definition is unusable (empty, collinear, not on the mesh)."""


class InputError(UCIError):
    """A file or parameter given by the user is malformed or unknown."""
