"""What a :class:`~casadi_interp.results.result.PlanResult` prints: ``summary()`` (the CLI's
report), ``str`` (a few lines) and ``repr`` (one line), numbers labelled with their units."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["end_label", "error_text", "one_line", "short", "summary_text"]


def end_label(robot: Any) -> str:
    """"TCP" when a tool was added (``with_tool``, a problem file's ``tool``), else "flange":
    what the robot's FK and a Target's pose refer to."""
    added = (getattr(robot, "source", None) or {}).get("added", ())
    return "TCP" if any(a.get("kind") == "tool" for a in added) else "flange"


def error_text(res: Any) -> str:
    """The final errors; with a tolerance, the error beyond it and, within it, that it is
    within (with the distance to the exact goal)."""
    e, tgt = res.errors, res.target
    tol_p = float(getattr(tgt, "position_tolerance", 0.0) or 0.0)
    tol_o = float(getattr(tgt, "orientation_tolerance", 0.0) or 0.0)
    pos = f"position {e.get('position', np.nan):.2e} m"
    rot = f"rotation {e.get('rotation', np.nan):.2e}"
    if tol_p or tol_o:
        T = res.trajectory.duration
        pose = res.robot.fk(res.trajectory.state(T)[0])
        if tol_p:
            d = float(np.linalg.norm(pose[:3, 3] - tgt.position))
            state = "within" if e.get("position", np.nan) == 0 else "beyond"
            pos += f" beyond the tolerance {tol_p:g} m ({state} it: {d:.2e} m from the point)"
        if tol_o:
            state = "within" if e.get("rotation", np.nan) == 0 else "beyond"
            rot += f" rad beyond the tolerance {tol_o:g} rad ({state} it)"
    return f"{pos}, {rot}, twist {e.get('twist', np.nan):.2e}"


def _ratios(res: Any) -> str:
    return ", ".join(f"{k} {v:.3f}" for k, v in res.max_ratio.items())


def summary_text(res: Any) -> str:
    """A few human-readable lines: status, cost, final errors, limit ratios, violations."""
    lines = [
        f"status: {res.status} (success: {res.success})",
        f"iterations: {res.iterations}, solve time {res.solve_time * 1e3:.1f} ms,"
        f" build time {res.build_time * 1e3:.1f} ms"
        + (f", attempt {res.winner!r}" if res.winner else ""),
        f"loss (eq. 12, angles modulo 2π): {res.loss:.3e}",
        f"final error ({end_label(res.robot)}): {error_text(res)}",
        "largest |value|/limit on the dense grid: " + _ratios(res),
    ]
    search = next((a for a in res.attempts if a.name == "minimum-time search"), None)
    if search is not None and search.success:
        lines.append(f"minimum time: {search.status}")
    for name, qs in res.constraint_report.items():
        lines += [f"{name} {q}: worst {w['value']:.4g} (bound {w['limit']:.4g}) at t ="
                  f" {w['time']:.3f} s" for q, w in qs.items()]  # fmt: skip
    lines += _clearance_lines(res)
    for v in res.violations:
        lines.append(f"VIOLATION: {v}")
    floor = res.clearance.get("floor")
    planned_floor = bool((getattr(res, "workspace", None) or {}).get("floor"))
    if floor is not None and floor < 0 and not planned_floor:
        lines.append(f"warning: a link dips {-floor:.3g} m below the base plane z = 0 (not"
                     " checked: plan with floor=True to keep the arm above it)")  # fmt: skip
    if res.message and not res.success:
        lines.append(f"why: {res.message}")
    return "\n".join(lines)


def _clearance_lines(res: Any) -> list[str]:
    """With a workspace: the least distance to each obstacle and to the floor along the plan,
    against the clearance it was planned with (from the result's clearance report)."""
    ws = getattr(res, "workspace", None) or {}
    obstacles = ws.get("obstacles", ())
    if not (obstacles or ws.get("floor")):
        return []
    c = res.clearance
    need = float(ws.get("clearance", 0.0))
    keys = [(f"obstacle {i}", f"obstacle {i} ({type(ob).__name__.lower()})")
            for i, ob in enumerate(obstacles)]  # fmt: skip
    if ws.get("floor"):
        keys.append(("floor", "floor"))
    parts = [f"{label} {c[key]:.4g} m" for key, label in keys if key in c]
    return [f"least distance (clearance {need:g} m required): " + ", ".join(parts)] if parts else []


def short(res: Any) -> str:
    """``str(result)``: success and status, T, the worst limit ratios, the goal errors (and
    why, after a failure); ``summary()`` has the rest."""
    lines = [f"PlanResult: {res.status} (success: {res.success}), T = {res.duration:.6g} s,"
             f" robot {res.robot.name!r}",
             "  largest |value|/limit: " + (_ratios(res) or "-"),
             f"  final error ({end_label(res.robot)}): {error_text(res)}"]  # fmt: skip
    if res.violations:
        lines.append(f"  {len(res.violations)} violation(s), the first: {res.violations[0]}")
    if res.message and not res.success:
        lines.append(f"  why: {res.message}")
    return "\n".join(lines)


def one_line(res: Any) -> str:
    """``repr(result)``: one line, no arrays."""
    return (f"<PlanResult {res.status} success={res.success} T={res.duration:.6g} s"
            f" robot={res.robot.name!r} loss={res.loss:.3g} violations={len(res.violations)}>")
