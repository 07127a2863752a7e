"""The parameter checks: :class:`ParameterError` and the range checks that raise it.

Every check raises :class:`ParameterError` with one line naming the parameter, the value and the
allowed range, before any mesh is built. The error is documented, and printed in tracebacks, as
``clce_fem.model.params.ParameterError`` (:mod:`clce_fem.model.params` re-exports it).

Examples
--------
>>> from clce_fem.model.params import Loading
>>> Loading(pmax=float("nan"))
Traceback (most recent call last):
    ...
clce_fem.model.params.ParameterError: pmax = nan is out of range: allowed a finite number
"""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """A parameter outside its allowed range.

    Parameters
    ----------
    message : str
        One line: the parameter's name, its value and the allowed range.

    Examples
    --------
    >>> from clce_fem.model.params import Loading, ParameterError
    >>> try:
    ...     Loading(pmax=-5.0)
    ... except ParameterError as err:
    ...     print(err)
    pmax = -5.0 is out of range: allowed pmax > 0 (kPa)
    """


# Its public name (documented, printed in tracebacks, pickled): clce_fem.model.params re-exports it.
ParameterError.__module__ = "clce_fem.model.params"


def _check(ok: bool, name: str, value: object, allowed: str) -> None:
    if not ok:
        raise ParameterError(f"{name} = {value!r} is out of range: allowed {allowed}")


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number") from None
    _check(math.isfinite(v), name, value, "a finite number")
    return v
