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

        ``J`` is symmetric; its pattern is the full band of half-width 3 (node-by-node
        unknowns), with one dense border row and column for the volume controls.
        """
        return self._functions(control)[1]

    def band_function(self, control: str) -> ca.Function:
        """``band(y, parameters) -> (band, border, corner, residual)``: the Jacobian in band storage.

        ``band[3 + d, j] = J[j + d, j]`` for ``d = -3..3`` (LAPACK-style, entries outside
        the matrix are zero); ``border`` is the last column above the corner for the
        volume controls (empty otherwise), ``corner`` its diagonal entry.  Only dense
        slices of mapped element outputs are used, so generated code stays small.
        """
        return self._functions(control)[2]

    def reference_functions(self, control: str) -> tuple[ca.Function, ca.Function]:
        """Residual and Jacobian by ``casadi.hessian`` of ``L`` (independent check of the assembly)."""
        key = ("reference", control)
        if key not in self.cache:
            y, stationary = self.unknowns(control)
            hessian, gradient = ca.hessian(stationary, y)
            name = control.replace("-", "_")
            self.cache[key] = (
                ca.Function(f"reference_residual_{name}", [y, self._params], [gradient], ["y", "parameters"], ["residual"]),
                ca.Function(f"reference_jacobian_{name}", [y, self._params], [hessian, gradient],
                            ["y", "parameters"], ["jacobian", "residual"]),
            )
        return self.cache[key]

    def _functions(self, control: str) -> tuple[ca.Function, ...]:
        cache = self.cache
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {CONTROLS}, got {control!r}")
        if control not in cache:
            if self.layout.kind != "inflation":
                residual, jacobian = self.reference_functions(control)
                cache[control] = (residual, jacobian, None)
            else:
                cache[control] = self._assembled_functions(control)
        return cache[control]

    # ------------------------------------------------------------------ assembly from element kernels
    def _kernel(self) -> ca.Function:
        """Element kernel: energy terms and the gradient and Hessian of ``Pi_e`` in ``q_e``.

        Inputs and outputs are scalars, so mapped over the elements they are contiguous
        ``1 x N`` rows and the assembly needs only contiguous slices.  Outputs:
        ``internal, volume, fluid_work, fluid_volume``, the gradient ``g`` (4), the Hessian
        ``H`` (16, column-major), the gradients of the volume (4) and of the fluid volume
        (4) in ``q_e``, and ``d fluid_volume / d level``.
        """
        if "kernel" in self.cache:
            return self.cache["kernel"]
        material = self.case.material
        r0, z0, r1, z1 = (ca.SX.sym(n) for n in ("r0", "z0", "r1", "z1"))
        qe = ca.vertcat(r0, z0, r1, z1)
        h, dz_ref = ca.SX.sym("h"), ca.SX.sym("dZ")
        mat = ca.SX.sym("material", len(self._material_names))
        width, pressure, density, level = (ca.SX.sym(n) for n in ("width", "pressure", "density", "level"))
        l1 = ca.sqrt((r1 - r0) ** 2 + (z1 - z0) ** 2) / dz_ref
        l2 = (r0 + r1) / 2
        parameters = tuple(mat[i] for i in range(mat.numel()))
        w = membrane_energy(material, l1, l2, parameters, self.energy_kind, self.case.switching, width)
        internal = 2 * math.pi * h * w * dz_ref
        volume = math.pi * (z1 - z0) * (r0**2 + r0 * r1 + r1**2) / 3
        below0, below1 = ca.fmax(level - z0, 0), ca.fmax(level - z1, 0)
        fluid_work = math.pi * l2**2 * (below0**2 - below1**2) / 2
        fluid_volume = math.pi * l2**2 * (below0 - below1)
        potential = internal - pressure * volume - density * fluid_work
        hess, grad = ca.hessian(potential, qe)
        g_volume, g_fluid = ca.gradient(volume, qe), ca.gradient(fluid_volume, qe)
        outputs = [internal, volume, fluid_work, fluid_volume]
        outputs += [grad[a] for a in range(4)]
        outputs += [hess[a, b] for b in range(4) for a in range(4)]
        outputs += [g_volume[a] for a in range(4)] + [g_fluid[a] for a in range(4)]
        outputs += [ca.gradient(fluid_volume, level)]
        kernel = ca.Function("element_kernel", [r0, z0, r1, z1, h, dz_ref, mat, width, pressure, density, level],
                             outputs)
        self.cache["kernel"] = kernel
        return kernel

    @staticmethod
    def _node_kernel() -> ca.Function:
        """Interior node ``i`` from its left element ``i-1`` and right element ``i``.

        Outputs the node's two residual entries, its two band columns (7 entries each,
        ``d = -3..3``), and its entries of the volume and fluid-volume gradients.  The
        inputs are scalars (left then right element, for g, H, gV, gVf in turn), so mapped
        over the nodes they are contiguous slices of the element rows.
        """
        sizes = (("g", 4), ("H", 16), ("gV", 4), ("gVf", 4))
        left_in = {name: [ca.SX.sym(f"{name}_left_{k}") for k in range(n)] for name, n in sizes}
        right_in = {name: [ca.SX.sym(f"{name}_right_{k}") for k in range(n)] for name, n in sizes}
        gl, gr = ca.vertcat(*left_in["g"]), ca.vertcat(*right_in["g"])
        hl, hr = ca.vertcat(*left_in["H"]), ca.vertcat(*right_in["H"])
        vl, vr = ca.vertcat(*left_in["gV"]), ca.vertcat(*right_in["gV"])
        fl, fr = ca.vertcat(*left_in["gVf"]), ca.vertcat(*right_in["gVf"])
        inputs = [v for name, _ in sizes for v in left_in[name] + right_in[name]]

        def left(a: int, b: int) -> ca.SX:
            return hl[a + 4 * b]

        def right(a: int, b: int) -> ca.SX:
            return hr[a + 4 * b]

        zero = ca.SX(0)
        column_r = [zero, left(0, 2), left(1, 2), left(2, 2) + right(0, 0), left(3, 2) + right(1, 0),
                    right(2, 0), right(3, 0)]
        column_z = [left(0, 3), left(1, 3), left(2, 3) + right(0, 1), left(3, 3) + right(1, 1), right(2, 1),
                    right(3, 1), zero]
        return ca.Function(
            "node_kernel", inputs,
            [gl[2:4] + gr[0:2], ca.densify(ca.vertcat(*column_r, *column_z)), vl[2:4] + vr[0:2], fl[2:4] + fr[0:2]],
            [str(v) for v in inputs], ["residual", "band_columns", "volume_gradient", "fluid_volume_gradient"],
        )

    def _assembled_functions(self, control: str) -> tuple[ca.Function, ca.Function, ca.Function]:
        n_el = self.elements
        lay = self.parameter_layout
        params = ca.MX.sym("parameters", self.parameter_size)
        extra = control in ("volume", "fluid-volume")
        y = ca.MX.sym("y", self.size + (1 if extra else 0))
        x = y[: self.size]
        pressure = y[self.size] if control == "volume" else params[lay["pressure"]]
        level = y[self.size] if control == "fluid-volume" else params[lay["level"]]
        # gas-volume control has no fluid (its L is U - F z_N - p (V - V*))
        density = ca.MX(0.0) if control == "volume" else params[lay["density"]]
        force = params[lay["force"]]
        q = self._nodal_vector(x, params)
        r_nodes, z_nodes = q[0 : 2 * n_el + 2 : 2].T, q[1 : 2 * n_el + 2 : 2].T
        names = self._material_names
        mat = params[lay[names[0]].start : lay[names[-1]].stop] if names else ca.MX(0, 1)
        lengths = self.element_lengths
        uniform = bool(np.allclose(lengths, lengths.mean(), rtol=1e-12, atol=0))
        dz_ref = ca.DM(self.case.aspect / n_el) if uniform else ca.DM(lengths).T
        # inputs 5 (dZ when uniform) and 6-10 (material, width, loads) are shared by all
        # elements: passed once, not repeated, so no index arrays enter the generated code
        shared = [5, 6, 7, 8, 9, 10] if uniform else [6, 7, 8, 9, 10]
        out = self._kernel().map("elements", "serial", n_el, shared, [])(
            r_nodes[:, :n_el], z_nodes[:, :n_el], r_nodes[:, 1:], z_nodes[:, 1:], params[lay["thickness"]].T, dz_ref,
            mat, params[lay["width"]], pressure, density, level)
        internal, volume, fluid_work, fluid_volume = (ca.sum2(o) for o in out[:4])
        g, hess, g_volume, g_fluid = out[4:8], out[8:24], out[24:28], out[28:32]
        d_fluid_d_level = ca.sum2(out[32])

        node_inputs = []
        for block in (g, hess, g_volume, g_fluid):
            node_inputs += [o[:, : n_el - 1] for o in block] + [o[:, 1:] for o in block]
        node = self._node_kernel().map(n_el - 1, "serial")(*node_inputs)
        node_residual, band_columns, node_volume, node_fluid = node
        band = ca.reshape(band_columns, 7, 2 * (n_el - 1))  # dense: the node kernel densifies
        top_free = self.layout.top_free
        last = n_el - 1

        def top_entry(block: list, k: int) -> ca.MX:  # z_N component of the last element
            return block[k][:, last]

        def with_top(vector: ca.MX, block: list, shift: ca.MX | None = None) -> ca.MX:
            vector = ca.reshape(vector, -1, 1)
            if not top_free:
                return vector
            entry = top_entry(block, 3)
            return ca.vertcat(vector, entry if shift is None else entry + shift)

        residual_x = with_top(node_residual, g, -force)
        if top_free:
            def h_last(a: int, b: int) -> ca.MX:
                return hess[a + 4 * b][:, last]

            nil = ca.MX(ca.DM(0.0))  # a dense zero: no sparsity pattern enters the code
            r_last = ca.vertcat(band[:5, -2], h_last(3, 0), nil)
            z_last = ca.vertcat(band[:4, -1], h_last(3, 1), nil, nil)
            top = ca.vertcat(nil, h_last(0, 3), h_last(1, 3), h_last(3, 3), nil, nil, nil)
            band = ca.horzcat(band[:, :-2], r_last, z_last, top)
        if control == "volume":
            border = -with_top(node_volume, g_volume)
            corner = ca.MX(1, 1)
            residual = ca.vertcat(residual_x, -(volume - params[lay["volume"]]))
        elif control == "fluid-volume":
            border = -density * with_top(node_fluid, g_fluid)
            corner = -density * d_fluid_d_level
            residual = ca.vertcat(residual_x, density * (params[lay["fluid_volume"]] - fluid_volume))
        else:
            border, corner, residual = ca.MX(0, 1), ca.MX(0, 1), residual_x
        n = self.size
        k_sparse = ca.MX(ca.Sparsity.banded(n, 3), _band_nonzeros(band, n))
        if extra:
            jacobian = ca.vertcat(ca.horzcat(k_sparse, border), ca.horzcat(border.T, corner))
        else:
            jacobian = k_sparse
        potential = internal - pressure * volume - density * fluid_work - force * q[2 * n_el + 1]
        name = control.replace("-", "_")
        io = ["y", "parameters"]
        self.cache[("export energy", control)] = ca.Function(
            f"energy_{name}", [y, params], [potential, internal, volume, fluid_volume], io,
            ["potential", "internal", "volume", "fluid_volume"])
        band = ca.densify(band)
        return (
            ca.Function(f"residual_{name}", [y, params], [residual], io, ["residual"]),
            ca.Function(f"jacobian_{name}", [y, params], [jacobian, residual], io, ["jacobian", "residual"]),
            ca.Function(f"band_{name}", [y, params], [band, ca.densify(border), ca.densify(corner), residual], io,
                        ["band", "border", "corner", "residual"]),
        )

    def export_energy_function(self, control: str) -> ca.Function:
        """``energy(y, parameters) -> (potential, internal, volume, fluid_volume)`` from the kernels."""
        self._functions(control)
        return self.cache[("export energy", control)]


def _band_nonzeros(band: ca.MX, n: int) -> ca.MX:
    """Column-major nonzeros of the full band (half-width 3) from band storage ``7 x n``."""
    if n <= 6:
        pieces = [band[max(0, 3 - j) : 7 - max(0, j + 4 - n), j] for j in range(n)]
        return ca.vertcat(*pieces)
    head = [band[3:, 0], band[2:, 1], band[1:, 2]]
    tail = [band[:6, n - 3], band[:5, n - 2], band[:4, n - 1]]
    return ca.vertcat(*head, ca.reshape(band[:, 3 : n - 3], -1, 1), *tail)
