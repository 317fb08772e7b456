r"""The discrete potential and its exact derivatives, as CasADi functions built once.

Per element ``e`` between nodes ``i`` and ``i+1`` (``dZ`` its undeformed length)::

    lambda1_e = sqrt((r_{i+1} - r_i)^2 + (z_{i+1} - z_i)^2) / dZ
    lambda2_e = (r_i + r_{i+1}) / 2,              h_e = h(Z_mid)
    U_e  = 2 pi h_e W_R(lambda1_e, lambda2_e) dZ
    V_e  = pi (z_{i+1} - z_i)(r_i^2 + r_i r_{i+1} + r_{i+1}^2) / 3          (frustum)
    Fl_e = pi lambda2_e^2 [Q(zw - z_i) - Q(zw - z_{i+1})],  Q(s) = max(s, 0)^2 / 2
    Vf_e = d Fl_e / d zw = pi lambda2_e^2 [max(zw - z_i, 0) - max(zw - z_{i+1}, 0)]

and the total potential ``Pi = sum U_e - p sum V_e - rho sum Fl_e - F z_N``.

One SX element function is mapped over the elements, so the expression graph and the
generated code stay small at any ``N``.  The unknowns are the free nodal values ordered
node by node (``r_1, z_1, r_2, z_2, ...``), so the Hessian is banded.  Everything that
changes between solves (loads, targets, smoothing width, material parameters, end
values, thickness) is one symbolic parameter vector whose layout is
:attr:`Problem.parameter_layout`.

Controls and their unknowns ``y`` (residual = gradient of a stationary function ``L``):

==================  ===============  ================================================
control             unknowns         ``L(y)``
==================  ===============  ================================================
``pressure``        ``x``            ``Pi(x)`` at the given ``p``
``fluid-level``     ``x``            ``Pi(x)`` at the given ``zw``
``volume``          ``x, p``         ``U - F z_N - p (V - V*)``
``fluid-volume``    ``x, zw``        ``Pi(x, zw) + rho zw Vf*``
==================  ===============  ================================================

The Jacobian of every residual is symmetric (a Hessian of ``L``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..case import Case
from ..model.relaxation import membrane_energy

CONTROLS = ("pressure", "volume", "fluid-level", "fluid-volume")

SCALAR_PARAMETERS = ("pressure", "density", "level", "force", "volume", "fluid_volume", "width")


@dataclass(frozen=True)
class Layout:
    """Which nodal values are unknown.

    ``inflation``: ``r_0, z_0 = 0, r_N`` fixed, ``z_N`` fixed (``fixed`` end) or free
    (``axial-force``).  ``prestretch``: ``z_0 = 0`` and ``z_N = delta L`` fixed, both end
    radii free (the standard pre-stretch).
    """

    kind: str
    top_free: bool

    def free_dofs(self, elements: int) -> np.ndarray:
        """Indices into the node-interleaved vector ``[r_0, z_0, ..., r_N, z_N]``."""
        n = elements
        interior = np.arange(2, 2 * n)
        if self.kind == "prestretch":
            return np.concatenate([[0], interior, [2 * n]])
        if self.top_free:
            return np.concatenate([interior, [2 * n + 1]])
        return interior


class Problem:
    """CasADi functions of one case's discrete potential, built once.

    Parameters
    ----------
    case : Case
        The membrane.
    layout : Layout, optional
        Which nodal values are unknown; default from ``case.end``.
    energy : str, optional
        Override ``case.energy`` (the standard pre-stretch uses ``"standard"``).
    """

    def __init__(self, case: Case, layout: Layout | None = None, energy: str | None = None):
        self.case = case
        self.layout = layout or Layout("inflation", case.end == "axial-force")
        self.energy_kind = energy or case.energy
        n = case.elements
        self.elements = n
        self.grid = np.linspace(0.0, case.aspect, n + 1)
        self.element_lengths = np.diff(self.grid)
        self.midpoints = 0.5 * (self.grid[1:] + self.grid[:-1])
        self.thickness = np.asarray(case.thickness(self.midpoints / case.aspect), dtype=float)
        self.free = self.layout.free_dofs(n)
        self.size = int(self.free.size)
        material_names = tuple(case.material.parameter_names)
        names = SCALAR_PARAMETERS + material_names + ("bottom_radius", "top_radius", "top_position")
        layout: dict[str, slice] = {name: slice(i, i + 1) for i, name in enumerate(names)}
        layout["thickness"] = slice(len(names), len(names) + n)
        self.parameter_layout = layout
        self.parameter_size = len(names) + n
        self._material_names = material_names
        self.cache: dict[Any, Any] = {}  # derived functions and solvers, built on first use
        self._build()

    # ------------------------------------------------------------------ parameters
    def parameters(self, **values: Any) -> np.ndarray:
        """A parameter vector: defaults from the case, overridden by ``values``.

        Defaults: no loads, smoothing width and material from the case, end radii 1,
        top at ``delta L``, thickness at the element midpoints.
        """
        out = np.zeros(self.parameter_size)
        defaults: dict[str, Any] = {
            "width": self.case.smooth_width,
            "density": self.case.fluid_density or 0.0,
            "bottom_radius": 1.0,
            "top_radius": 1.0,
            "top_position": self.case.delta * self.case.aspect,
            "thickness": self.thickness,
        }
        defaults.update(zip(self._material_names, self.case.material.parameter_values()))
        for name, value in {**defaults, **values}.items():
            if name not in self.parameter_layout:
                raise KeyError(f"unknown parameter {name!r}; known: {sorted(self.parameter_layout)}")
            out[self.parameter_layout[name]] = value
        return out

    def parameter(self, vector: np.ndarray, name: str) -> Any:
        """Read one named entry (a float, or the thickness array) from a vector."""
        value = np.asarray(vector)[self.parameter_layout[name]]
        return float(value[0]) if name != "thickness" else value.copy()

    # ------------------------------------------------------------------ assembly
    def _element_function(self) -> ca.Function:
        material = self.case.material
        qe = ca.SX.sym("q_e", 4)
        h = ca.SX.sym("h")
        dz_ref = ca.SX.sym("dZ")
        mat = ca.SX.sym("material", len(self._material_names))
        width = ca.SX.sym("width")
        level = ca.SX.sym("level")
        r0, z0, r1, z1 = qe[0], qe[1], qe[2], qe[3]
        l1 = ca.sqrt((r1 - r0) ** 2 + (z1 - z0) ** 2) / dz_ref
        l2 = (r0 + r1) / 2
        parameters = tuple(mat[i] for i in range(mat.numel()))
        w = membrane_energy(material, l1, l2, parameters, self.energy_kind, self.case.switching, width)
        internal = 2 * math.pi * h * w * dz_ref
        volume = math.pi * (z1 - z0) * (r0**2 + r0 * r1 + r1**2) / 3
        below0 = ca.fmax(level - z0, 0)
        below1 = ca.fmax(level - z1, 0)
        fluid_work = math.pi * l2**2 * (below0**2 - below1**2) / 2
        fluid_volume = math.pi * l2**2 * (below0 - below1)
        return ca.Function(
            "element",
            [qe, h, dz_ref, mat, width, level],
            [internal, volume, fluid_work, fluid_volume, l1, l2],
            ["q_e", "h", "dZ", "material", "width", "level"],
            ["internal", "volume", "fluid_work", "fluid_volume", "lambda1", "lambda2"],
        )

    def _nodal_vector(self, x: ca.MX, params: ca.MX) -> ca.MX:
        """Full node-interleaved ``[r_0, z_0, ..., r_N, z_N]`` from unknowns and parameters."""
        n = self.elements
        lay = self.parameter_layout
        fixed = {0: params[lay["bottom_radius"]], 1: ca.MX(0.0), 2 * n: params[lay["top_radius"]],
                 2 * n + 1: params[lay["top_position"]]}
        position = {int(dof): k for k, dof in enumerate(self.free)}
        pieces: list[ca.MX] = []
        dof = 0
        while dof < 2 * n + 2:
            if dof in position:
                start = position[dof]
                stop = start
                while dof + (stop - start) + 1 in position and position[dof + (stop - start) + 1] == stop + 1:
                    stop += 1
                pieces.append(x[start : stop + 1])
                dof += stop - start + 1
            else:
                pieces.append(fixed[dof])
                dof += 1
        return ca.vertcat(*pieces)

    def _build(self) -> None:
        n = self.elements
        lay = self.parameter_layout
        x = ca.MX.sym("x", self.size)
        params = ca.MX.sym("parameters", self.parameter_size)
        q = self._nodal_vector(x, params)
        nodes = ca.reshape(q, 2, n + 1)
        qe = ca.vertcat(nodes[:, :n], nodes[:, 1:])
        element = self._element_function()
        self.element_function = element
        mapped = element.map(n, "serial")
        mat = params[lay[self._material_names[0]].start : lay[self._material_names[-1]].stop] if self._material_names else ca.MX(0, 1)
        outs = mapped(qe, params[lay["thickness"]].T, ca.DM(self.element_lengths).T, mat, params[lay["width"]], params[lay["level"]])
        internal, volume, fluid_work, fluid_volume, l1, l2 = (ca.sum2(o) if k < 4 else o.T for k, o in enumerate(outs))
        pressure, density, force = params[lay["pressure"]], params[lay["density"]], params[lay["force"]]
        top = q[2 * n + 1]
        potential = internal - pressure * volume - density * fluid_work - force * top
        self._x, self._params = x, params
        self._symbols = dict(internal=internal, volume=volume, fluid_work=fluid_work,
                             fluid_volume=fluid_volume, potential=potential, top=top)
        self.energy = ca.Function(
            "energy", [x, params],
            [potential, internal, volume, fluid_work, fluid_volume, q, l1, l2],
            ["x", "parameters"],
            ["potential", "internal", "volume", "fluid_work", "fluid_volume", "nodes", "lambda1", "lambda2"],
        )

    @property
    def stress_function(self) -> ca.Function:
        """``stresses(lambda1, lambda2, parameters) -> (W, dW/dl1, dW/dl2)`` per element.

        The energy is the case's (relaxed or standard) density, so the derivatives give the
        membrane forces ``T1 = h W1/lambda2``, ``T2 = h W2/lambda1``.
        """
        if "stresses" not in self.cache:
            l1, l2 = ca.SX.sym("lambda1"), ca.SX.sym("lambda2")
            mat = ca.SX.sym("material", len(self._material_names))
            width = ca.SX.sym("width")
            parameters = tuple(mat[i] for i in range(mat.numel()))
            w = membrane_energy(self.case.material, l1, l2, parameters, self.energy_kind, self.case.switching, width)
            element = ca.Function("element_stress", [l1, l2, mat, width], [w, ca.gradient(w, l1), ca.gradient(w, l2)])
            mapped = element.map(self.elements, "serial")
            a, b = ca.MX.sym("lambda1", 1, self.elements), ca.MX.sym("lambda2", 1, self.elements)
            params = ca.MX.sym("parameters", self.parameter_size)
            lay = self.parameter_layout
            names = self._material_names
            mat_mx = params[lay[names[0]].start : lay[names[-1]].stop] if names else ca.MX(0, 1)
            self.cache["stresses"] = ca.Function(
                "stresses", [a, b, params], mapped(a, b, mat_mx, params[lay["width"]]),
                ["lambda1", "lambda2", "parameters"], ["energy_density", "dW_dl1", "dW_dl2"],
            )
        return self.cache["stresses"]

    # ------------------------------------------------------------------ controls
    def unknowns(self, control: str) -> tuple[ca.MX, ca.MX]:
        """``(y, L)``: the unknowns of a control and the function whose gradient vanishes."""
        s = self._symbols
        x, params = self._x, self._params
        lay = self.parameter_layout
        if control in ("pressure", "fluid-level"):
            return x, s["potential"]
        if control == "volume":
            p = ca.MX.sym("p")
            lagrangian = s["internal"] - params[lay["force"]] * s["top"] - p * (s["volume"] - params[lay["volume"]])
            return ca.vertcat(x, p), lagrangian
        if control == "fluid-volume":
            zw = ca.MX.sym("zw")
            # the potential again, with the level an unknown instead of a parameter
            params_zw = ca.vertcat(params[: lay["level"].start], zw, params[lay["level"].stop :])
            pot = self.energy(x, params_zw)[0]
            density = params[lay["density"]]
            return ca.vertcat(x, zw), pot + density * zw * params[lay["fluid_volume"]]
        raise ValueError(f"control must be one of {CONTROLS}, got {control!r}")

    def residual_function(self, control: str) -> ca.Function:
        """``residual(y, parameters)``: gradient of ``L`` with respect to the unknowns."""
        return self._functions(control)[0]

    def jacobian_function(self, control: str) -> ca.Function:
        """``jacobian(y, parameters) -> (J, residual)``: the exact sparse Hessian of ``L``.

        ``J`` is symmetric and banded (with one dense border row and column for the
        volume controls).  It is built with ``casadi.hessian``, which colours the
        symmetric pattern, so the dense border costs two directions, not ``N``.
        """
        return self._functions(control)[1]

    def _functions(self, control: str) -> tuple[ca.Function, ca.Function]:
        cache = self.cache
        if control not in cache:
            y, stationary = self.unknowns(control)
            hessian, gradient = ca.hessian(stationary, y)
            name = control.replace("-", "_")
            f_res = ca.Function(f"residual_{name}", [y, self._params], [gradient], ["y", "parameters"], ["residual"])
            f_jac = ca.Function(
                f"jacobian_{name}", [y, self._params], [hessian, gradient],
                ["y", "parameters"], ["jacobian", "residual"],
            )
            cache[control] = (f_res, f_jac)
        return cache[control]
