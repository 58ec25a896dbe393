"""User-facing errors and warnings.

Every error a user can cause (bad geometry, bad names, singular problems, malformed files) is raised
as a subclass of :class:`UCIError`; the CLI prints its message without a traceback. A model that is
usable but suspicious gets a :class:`UCIWarning`.
"""
import errno
import warnings

import numpy as np


class UCIError(Exception):
    """Base class for errors caused by the user's input or model."""


class ModelError(UCIError):
    """The FE model or its reduction is ill-posed (singular, unconstrained, inconsistent)."""


class InterfaceError(UCIError):
    """An interface definition is unusable (empty, collinear, not on the mesh)."""


class InputError(UCIError):
    """A file or parameter given by the user is malformed or unknown."""


class UCIWarning(UserWarning):
    """A model is usable but suspicious (e.g. a reference point far from its interface, a
    non-reciprocal or active component)."""


#: NumPy's warning that a complex value lost its imaginary part (raised as an error where
#: :func:`complex_discard_is_an_error` was called)
ComplexDiscarded = np.exceptions.ComplexWarning


def complex_discard_is_an_error() -> None:
    """NumPy's ComplexWarning — an imaginary part silently dropped where a real value was expected — raised
    as an error in this process: a complex load, stiffness or spectrum must never become real without a
    word. The CLI and its worker processes call this; the test suite sets the same filter."""

    warnings.filterwarnings("error", category=ComplexDiscarded)


def machine_error(exc: OSError) -> bool:
    """Whether an OSError is the machine's, not the input's and not a defect: the disk full (or over
    quota, or a file too large for it), read-only, or not ours to write."""

    return exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES, errno.EPERM)
