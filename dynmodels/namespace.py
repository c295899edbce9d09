"""The array namespace of a plant's right-hand side: numpy, or the namespace of the arrays it is given.

The plants' ``f`` (and ``f_truth``, a population's ``growth``) are written once for numpy and for JAX
(``dynmodels.autodiff``): they take their functions from ``xp = array_namespace(x, u)`` (``xp.sin``,
``xp.where``) and build their result with ``stack(xp, rows)``. For numpy arrays, numbers and lists the
namespace is numpy itself, so the numpy results are the bits they were before; for any other array it
is the array's own ``__array_namespace__()`` (the array API standard's protocol: a JAX array, and a JAX
tracer under ``jax.jit``, ``jax.jacfwd`` or ``jax.grad``, give ``jax.numpy``). Nothing here imports JAX.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError

# What numpy's functions take as they are: no namespace of their own to look up.
_NUMPY_TYPES = (np.ndarray, np.generic, float, int, complex, bool, list, tuple)


def array_namespace(*arrays):
    """The array namespace of the arguments: numpy for numpy arrays, numbers, lists and None, else the
    namespace of the first argument that is not numpy's (``a.__array_namespace__()``).

    Parameters
    ----------
    *arrays : array_like
        The arrays a function computes with (a state x, an input u, a parameter).

    Returns
    -------
    module
        ``numpy``, or for instance ``jax.numpy`` for a JAX array or tracer.

    Raises
    ------
    InputError
        Two arguments of two different namespaces other than numpy (numpy mixes with any one other:
        its arrays are constants there).

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels.namespace import array_namespace
    >>> array_namespace(np.zeros(2), 1.0, [0.5]) is np
    True
    """
    found = None
    for a in arrays:
        if a is None or isinstance(a, _NUMPY_TYPES):
            continue
        get = getattr(a, "__array_namespace__", None)
        if get is None:  # neither numpy's nor an array API array: numpy converts what it can
            continue
        xp = get()
        if xp is np:
            continue
        if found is not None and xp is not found:
            raise InputError(f"arrays of two namespaces, {found.__name__} and {xp.__name__}: give one kind "
                             f"(numpy arrays mix with either)")
        found = xp
    return np if found is None else found


def stack(xp, rows):
    """The rows (numbers, or arrays of one shape) as one array along a new first axis: a state's x_dot
    from its components, or columns (n, B) from n rows (B,).

    numpy builds it with ``np.array(rows)`` (a tenth of ``np.stack``'s cost on a few numbers, and the same
    bits), any other namespace with ``xp.stack``.

    Parameters
    ----------
    xp : module
        The namespace (``array_namespace``).
    rows : sequence
        The components, each a number or an array of one common shape.

    Returns
    -------
    array
        Shape (len(rows), ...).

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels.namespace import stack
    >>> stack(np, [1.0, np.float64(2.0)])
    array([1., 2.])
    """
    if xp is np:
        return np.array(rows)
    return xp.stack([xp.asarray(r) for r in rows])


def is_number(value) -> bool:
    """Whether ``value`` is a plain number (a Python or numpy scalar), not an array or a traced value:
    a branch on a parameter (the vehicle's linear tyre at F_peak = 0) may then be taken in Python, once,
    as numpy always took it; a traced parameter (its gradient) takes both branches through ``xp.where``.

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels.namespace import is_number
    >>> is_number(0.0), is_number(np.float64(1.0)), is_number(np.zeros(1))
    (True, True, False)
    """
    return isinstance(value, (float, int, np.generic)) and not isinstance(value, (bool, np.bool_))
