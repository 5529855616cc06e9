"""compliant: learn compliant manipulation skills from demonstrations and reproduce them with
online adaptation of stiffness, damping and feedforward force (Python bindings of the
``compliant`` Rust workspace).

Everything here is computed by the Rust crates the ``compliant`` command line uses, so the
numbers and the error messages are the CLI's. NumPy arrays go in and come out; batched calls run
without the GIL.

- :class:`Model`: a robot model from URDF (or ``"panda"``, ``"sawyer"``): ``rnea``,
  ``mass_matrix``, ``gravity``, ``jacobian``, ``frame_pose`` (pinocchio's conventions).
- :class:`Demonstration`: a demonstration from a CSV file or from arrays.
- :class:`CompliantError` and its subclasses :class:`ConfigError`, :class:`DataError`,
  :class:`ModelError`: ``str(e)`` is the CLI's message (file, line, key).
"""

from ._compliant import (  # noqa: F401
    CompliantError,
    ConfigError,
    DataError,
    Demonstration,
    Model,
    ModelError,
    __version__,
)

__all__ = [
    "CompliantError",
    "ConfigError",
    "DataError",
    "Demonstration",
    "Model",
    "ModelError",
    "__version__",
]
