"""The output files of a CLI batch: summary.csv rows appended one per finished target (flushed and
fsynced), the manifest that makes a batch resumable, the feasibility plot; the targets file is
read by :mod:`~casadi_interp.batch.targets`."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._util import atomic_write
from ..check.verify import Violation
from ..errors import InputError
from ..results.result import PlanResult
from ..task.target import Target
from .outcomes import legend
from .pool import TRANSIENT
from .targets import COLUMNS as COLUMNS
from .targets import POSITION, Row
from .targets import QUAT as QUAT
from .targets import RPY as RPY
from .targets import TWIST as TWIST
from .targets import read_targets as read_targets

# COLUMNS, QUAT, RPY, TWIST and read_targets (imported "as" themselves) lived here before
# batch_targets, and stay importable from here

QUANTITIES = ("position", "velocity", "acceleration", "jerk", "torque")
SUMMARY = (
    ("index", "line", "success", "status", "duration", "solve_time", "iterations", "x", "y", "z",
     "position_error", "rotation_error", "twist_error")
    + tuple(f"max_ratio_{q}" for q in QUANTITIES)
    + ("binding_limit", "suggested_duration", "message")
)  # fmt: skip
MANIFEST_SCHEMA = "casadi-interp-batch/1"


# ---- summary rows -------------------------------------------------------------------------------
def binding_limit(res: PlanResult) -> str:
    """The limit that bound a failed plan: its worst violation, else the diagnosis's."""
    if res.success:
        return ""
    lims = [v for v in res.violations if isinstance(v, Violation)]  # a collision's has no ratio
    if lims:
        v = max(lims, key=lambda v: v.ratio)
        return f"joint {v.joint_index + 1} ({v.joint}) {v.quantity} {v.ratio:.3g}x"
    diag = res.extras.get("diagnosis") or {}
    b = diag.get("binding") or []
    if b:
        j, nm, qty, r = max(b, key=lambda x: x[3])
        return f"joint {j + 1} ({nm}) {qty} {r:.3g}x"
    return ""


def binding_quantity(res: PlanResult) -> str:
    """ "solved", "unreachable", the bound quantity (e.g. "torque"), else the status."""
    if res.success:
        return "solved"
    text = binding_limit(res)
    for q in QUANTITIES:
        if f") {q} " in text:
            return q
    return res.status


def error_row(row: Row) -> dict:
    """The summary row of a target that could not be read (a malformed line)."""
    return {"index": row.index, "line": row.line, "success": 0, "status": "invalid_input",
            "message": row.error}  # fmt: skip


def summary_row(row: Row, res: PlanResult) -> dict:
    e, r = res.errors, res.max_ratio
    pos = res.target.position if isinstance(res.target, Target) else (math.nan,) * 3
    out = {"index": row.index, "line": row.line, "success": int(res.success),
           "status": res.status, "duration": res.problem.get("duration", res.duration),
           "solve_time": f"{res.solve_time:.6g}", "iterations": res.iterations,
           "x": pos[0], "y": pos[1], "z": pos[2],
           "position_error": e.get("position", ""), "rotation_error": e.get("rotation", ""),
           "twist_error": e.get("twist", ""),
           "binding_limit": binding_limit(res),
           "suggested_duration": "" if res.suggested_duration is None
           else f"{res.suggested_duration:.6g}",
           "message": " ".join(res.message.split())}  # fmt: skip
    for q in QUANTITIES:
        out[f"max_ratio_{q}"] = r.get(q, "")
    return {k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in out.items()}


def _line(values: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([values.get(k, "") for k in SUMMARY])
    return buf.getvalue()


class Summary:
    """summary.csv of a batch, appended one complete line per finished target (flushed and
    fsynced: a kill loses at most the line being written, which resume discards)."""

    def __init__(self, path: Path):
        self.path = path
        self.rows: dict[int, dict] = {}
        if path.exists():
            self._load()
        else:
            atomic_write(path, _line({k: k for k in SUMMARY}))
        self._f = open(path, "a", encoding="utf-8", newline="")  # noqa: SIM115 - closed in close()

    def _load(self) -> None:
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1  # a torn last line (killed mid-write) is dropped
        if end < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(end)
        text = data[:end].decode("utf-8")
        reader = csv.DictReader(io.StringIO(text))
        if reader.fieldnames is None or list(reader.fieldnames) != list(SUMMARY):
            raise InputError(f"{str(self.path)!r}: not a summary.csv of this version")
        for rec in reader:
            self.rows[int(rec["index"])] = rec  # the last line of an index wins

    def done(self) -> set[int]:
        """Indices with a final row (rows of targets lost with a worker are planned again)."""
        return {i for i, r in self.rows.items() if r["status"] not in TRANSIENT}

    def append(self, values: dict) -> None:
        self._f.write(_line(values))
        self._f.flush()
        os.fsync(self._f.fileno())
        self.rows[int(values["index"])] = {k: str(v) for k, v in values.items()}

    def close(self, sort: bool = True) -> None:
        """Close; with ``sort``, rewrite it atomically one row per index, in index order."""
        self._f.close()
        if sort:
            body = "".join(_line(self.rows[i]) for i in sorted(self.rows))
            atomic_write(self.path, _line({k: k for k in SUMMARY}) + body)


# ---- the manifest -------------------------------------------------------------------------------
def manifest(targets_sha256: str, n: int, options: Mapping) -> dict:
    return {"schema": MANIFEST_SCHEMA, "targets_sha256": targets_sha256, "n_targets": n,
            "options": dict(options)}  # fmt: skip


def prepare_out(out: Path, want: dict, force: bool) -> bool:
    """Make ``out`` ready for the batch ``want``: True if it resumes an earlier run of it.
    A folder that holds another batch is refused unless ``force`` (then cleared)."""
    mpath, spath = out / "batch.json", out / "summary.csv"
    have = None
    if mpath.exists():
        try:
            have = json.loads(mpath.read_text())
        except (OSError, json.JSONDecodeError):
            have = {}
    if have == want and spath.exists():
        return True
    if (have is not None or spath.exists()) and not force:
        why = "another batch (different targets file or options)" if have else "a summary.csv"
        raise InputError(f"--out {str(out)!r} holds {why}: use another folder, or --force to"
                         " replace it")  # fmt: skip
    for f in (spath, mpath, out / "feasibility.png"):
        f.unlink(missing_ok=True)
    res_dir = out / "results"
    if res_dir.is_dir():
        for f in res_dir.glob("*.json"):
            f.unlink()
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(mpath, json.dumps(want, indent=1))
    return False


def read_summary(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def plot_feasibility(rows: list[dict], path: Path, title: str = "") -> None:
    """A 3-D scatter of the target positions, coloured by status (failures: binding limit)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    pts = [r for r in rows if r.get("x") not in ("", None)]
    cats = legend(category(r) for r in pts)
    for c, label, colour in cats:
        sel = np.array([[float(r[k]) for k in POSITION] for r in pts if category(r) == c])
        ax.scatter(sel[:, 0], sel[:, 1], sel[:, 2], s=14, color=colour,
                   marker="o" if c == "solved" else "x", label=f"{label} ({len(sel)})")  # fmt: skip
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or f"{sum(r['success'] == '1' for r in rows)}/{len(rows)} targets planned")
    if cats:
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def save_figure(fig: Any, path: Path, dpi: int) -> None:
    """``fig`` as a PNG at ``path``, written atomically (rendered first: a failed render or an
    interrupted run leaves an earlier file whole)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write(path, buf.getvalue())


def category(r: Mapping) -> str:
    """A summary row's outcome category: "solved", "<status>: <bound quantity>" or the status."""
    if str(r.get("success")) == "1":
        return "solved"
    b = r.get("binding_limit", "")
    for q in QUANTITIES:
        if f") {q} " in b:
            return f"{r['status']}: {q}"
    return str(r["status"])
