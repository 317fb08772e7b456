"""Calling a CasADi Function on NumPy arrays without converting them.

An ordinary call ``f(a, b)`` converts every NumPy argument to a ``DM`` and every result
back; for the vectors of a path step (a few thousand numbers) that costs about 0.2 ms a
call, more than the compiled residual itself.  :class:`BufferedCall` uses
``Function.buffer()``: the inputs and outputs are NumPy arrays allocated once and handed
to CasADi as memory views, so a call copies the arguments into them and evaluates.

>>> import casadi as ca
>>> x = ca.MX.sym("x", 2)
>>> call = BufferedCall(ca.Function("f", [x], [2 * x, ca.sum1(x)]))
>>> [out.tolist() for out in call([1.0, 3.0])]
[[2.0, 6.0], [4.0]]
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class BufferedCall:
    """``call(*args) -> [outputs]`` of a CasADi Function through its buffer.

    Arguments are copied into preallocated input arrays (their sizes are checked: the
    buffer itself does not check them); the outputs are the preallocated output arrays
    (nonzeros, column-major), overwritten by the next call: copy what you keep.
    ``return_code`` is the evaluation's return code (0 on success) and ``stats()`` the
    Function's statistics of the last call.  Not for use from several threads at once.

    Parameters
    ----------
    function : casadi.Function
        The Function to call.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self.inputs = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._buffer, self._evaluate = function.buffer()
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array))
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array))

    def __call__(self, *args) -> list[np.ndarray]:
        """Evaluate the Function on ``args``.

        Parameters
        ----------
        *args : array_like
            One argument an input, each with the input's number of nonzeros (column-major).

        Returns
        -------
        list of numpy.ndarray
            The output arrays, overwritten by the next call.

        Raises
        ------
        TypeError
            For another number of arguments.
        ValueError
            For an argument of another size.
        """
        if len(args) != len(self.inputs):
            raise TypeError(f"{self.function.name()} takes {len(self.inputs)} arguments, got {len(args)}")
        for i, (target, value) in enumerate(zip(self.inputs, args)):
            value = np.asarray(value, dtype=float).ravel(order="F")
            if value.size != target.size:
                raise ValueError(f"argument {i} of {self.function.name()} must have {target.size} entries, "
                                 f"got {value.size}")
            target[:] = value
        self._evaluate()
        return self.outputs

    @property
    def return_code(self) -> int:
        """The return code of the last evaluation (0 on success)."""
        return int(self._buffer.ret())

    def stats(self) -> dict:
        """The Function's statistics of the last call.

        Returns
        -------
        dict
            CasADi's statistics (``success``, timings, ...).
        """
        return self._buffer.stats()
