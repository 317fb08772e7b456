r"""Uncertainty of fitted parameters from the Gauss-Newton Hessian of the reduced problem.

With ``J`` the Jacobian of the weighted misfits ``r_i = sqrt(w_i) (model_i - data_i)`` in
the parameters at the optimum (exact, :class:`~wrinkle_casadi.fitting.routes.Reduced`), the
residual variance ``s^2 = r.r / (m - k)`` (``m`` points, ``k`` parameters) and the
covariance ``s^2 (J^T J)^-1``: standard errors are the square roots of its diagonal, the
correlation its normalisation.  The parameters are *identifiable* when the Jacobian of the
relative changes ``d theta_j / s_j``, ``J diag(s)``, has a condition number at most
``IDENTIFIABLE_CONDITION``, with the scale ``s_j = max(|theta_j|, SCALE_FLOOR)`` (so that a
parameter fitted at 0 keeps its column); otherwise the right singular vector of the smallest singular
value is the combination of relative changes the data do not determine, and the standard
errors are not reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

IDENTIFIABLE_CONDITION = 1e6  # largest condition number of J diag(scale) that is reported as identifiable
SCALE_FLOOR = 1e-3  # smallest scale of a parameter's changes (below it, changes are absolute)


@dataclass(frozen=True)
class Uncertainty:
    """Standard errors, correlation and the identifiability verdict of fitted parameters."""

    standard_errors: np.ndarray | None
    correlation: np.ndarray | None
    rms: float
    residual_variance: float | None
    condition_number: float
    identifiable: bool
    combination: dict[str, float] | None  # the undetermined combination of relative changes

    def verdict(self) -> str:
        """One line saying whether the parameters are determined by the data."""
        if self.identifiable:
            return f"identifiable (condition number {self.condition_number:.3g})"
        terms = " ".join(f"{c:+.3f} d{name}/s_{name}" for name, c in self.combination.items())
        return (f"not identifiable: the data do not determine the combination {terms} of relative changes "
                f"(condition number {self.condition_number:.3g} > {IDENTIFIABLE_CONDITION:g})")


def uncertainty(names: list[str], theta: np.ndarray, misfit: np.ndarray, jacobian: np.ndarray,
                weight: np.ndarray) -> Uncertainty:
    """The :class:`Uncertainty` of ``theta``.

    Parameters
    ----------
    names : list of str
        The parameters.
    theta : numpy.ndarray
        Their fitted values.
    misfit : numpy.ndarray
        ``model_i - data_i`` (unweighted, in the data's units).
    jacobian : numpy.ndarray
        ``d model_i / d theta_j``, one row a point.
    weight : numpy.ndarray
        The weights ``w_i``.
    """
    m, k = jacobian.shape
    root = np.sqrt(weight)
    r = root * misfit
    j = root[:, None] * jacobian
    rms = float(np.sqrt(np.sum(weight * misfit**2) / np.sum(weight)))
    scale = np.maximum(np.abs(theta), SCALE_FLOOR)
    singular = np.linalg.svd(j * scale, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else float("inf")
    identifiable = bool(np.isfinite(condition) and condition <= IDENTIFIABLE_CONDITION)
    combination = None
    if not identifiable:
        _, _, vt = np.linalg.svd(j * scale)
        vector = vt[-1] / np.max(np.abs(vt[-1])) * np.sign(vt[-1][np.argmax(np.abs(vt[-1]))])
        combination = {name: float(c) for name, c in zip(names, vector)}
    variance = float(r @ r / (m - k)) if m > k else None
    errors = correlation = None
    if identifiable:
        inverse = np.linalg.inv(j.T @ j)
        spread = np.sqrt(np.diag(inverse))
        correlation = inverse / np.outer(spread, spread)  # independent of s^2
        errors = np.sqrt(variance) * spread if variance is not None else None
    return Uncertainty(errors, correlation, rms, variance, condition, identifiable, combination)
