"""The robot's named casadi.Function objects, built lazily and cached per robot."""

from __future__ import annotations

import casadi as ca

from . import dynamics, kinematics


class SymbolicRobot:
    """Mapping name → casadi.Function: fk, jacobian, twist, fk_twist, inverse_dynamics (RNEA),
    mass_matrix, coriolis_matrix, gravity_torque, lagrange_dynamics (Euler–Lagrange τ)."""

    NAMES = (
        "fk",
        "jacobian",
        "twist",
        "fk_twist",
        "inverse_dynamics",
        "mass_matrix",
        "coriolis_matrix",
        "gravity_torque",
        "lagrange_dynamics",
    )

    def __init__(self, robot):
        self._robot = robot
        self._f: dict[str, ca.Function] = {}

    def __getitem__(self, name: str) -> ca.Function:
        if name not in self._f:
            if name in ("fk", "jacobian", "twist", "fk_twist"):
                self._f.update(kinematics.build(self._robot))
            elif name == "inverse_dynamics":
                self._f[name] = self._rnea()
            elif name in self.NAMES:
                self._f.update(self._lagrange())
            else:
                raise KeyError(f"unknown function {name!r}; valid: {self.NAMES}")
        return self._f[name]

    def __getattr__(self, name: str) -> ca.Function:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError as e:
            raise AttributeError(str(e)) from None

    def __iter__(self):
        return iter(self.NAMES)

    def __len__(self):
        return len(self.NAMES)

    def keys(self):
        return self.NAMES

    def _syms(self):
        n = self._robot.dof
        return ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)

    def _rnea(self) -> ca.Function:
        q, qd, qdd = self._syms()
        tau = dynamics.rnea_expr(self._robot, q, qd, qdd)
        return ca.Function("inverse_dynamics", [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"])

    def _lagrange(self) -> dict[str, ca.Function]:
        q, qd, qdd = self._syms()
        M, C, G, tau = dynamics.lagrange_exprs(self._robot, q, qd, qdd)
        return {
            "mass_matrix": ca.Function("mass_matrix", [q], [M], ["q"], ["M"]),
            "coriolis_matrix": ca.Function("coriolis_matrix", [q, qd], [C], ["q", "qd"], ["C"]),
            "gravity_torque": ca.Function("gravity_torque", [q], [G], ["q"], ["G"]),
            "lagrange_dynamics": ca.Function(
                "lagrange_dynamics", [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"]
            ),
        }
