"""The redundancy-resolved end state (casadi_interp/planning/redundancy.py) on a 7-joint arm:
plans with it against plans without it (the paper seed's guesses as before it), in the same
process, interleaved per target.

    python benchmarks/bench_redundancy.py [--robot panda] [--n 60] [--n-tight 40] [--seed 0]
                                          [--codegen]

--n witnessed targets from rest at the robot's home (random_targets, T = 2 s) and --n-tight
tight moving-start problems (tight_targets), one warmed planner. Per mode: planned, median /
p95 / sum of the plan times, the sum of the winning solves' objectives, and the reach's
iterations; every success re-checked independently (bench_common.check: Pinocchio, 1 kHz +
knots, every limit). Prints the table and writes bench_redundancy.md into --out
(bench_redundancy_codegen.md with --codegen: the planner with codegen=True, whose C planner is
steered to the resolved end state, or to stage 1's end without it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_common as bc  # noqa: E402
from tight_targets import tight_cases  # noqa: E402

from casadi_interp.nlp.problem import Problem  # noqa: E402
from casadi_interp.planning import redundancy  # noqa: E402

ci = bc.ci


def _plan(planner, target, T, start, q0, resolved: bool):
    """One timed plan, with or without the resolved end state (optimal_end patched to None)."""
    keep = redundancy.optimal_end
    if not resolved:
        redundancy.optimal_end = lambda *a, **k: None  # type: ignore[assignment]
    try:
        kw = {"start": start} if start is not None else {"q0": q0}
        return bc.timed(planner.plan, target, T, raise_on_failure=False, **kw)
    finally:
        redundancy.optimal_end = keep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--n", type=int, default=60)
    ap.add_argument("--n-tight", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--codegen", action="store_true", help="plan with codegen=True")
    ap.add_argument("--out", type=Path, default=bc.HERE / "results")
    a = ap.parse_args(argv)
    robot = ci.load_robot(a.robot)
    oracle = bc.Oracle(robot)
    q0 = bc.start_of(robot)
    cases = [(t, 2.0, None) for t, _, _ in bc.witnesses(robot, a.n, a.seed)]
    cases += [(c.target, c.duration, c.start) for c in tight_cases(robot, a.n_tight, a.seed)]
    planner = ci.Planner(robot, codegen=a.codegen)
    planner.prepare()
    problem = Problem(robot, planner.spec)
    for resolved in (True, False):  # builds, untimed
        _plan(planner, cases[0][0], cases[0][1], cases[0][2], q0, resolved)
    stats = {True: [], False: []}
    for tg, T, start in cases:
        for resolved in (True, False):
            res, dt = _plan(planner, tg, T, start, q0, resolved)
            ok = bool(res.success) and bc.check(oracle, res, tg,
                                                q0=q0 if start is None else None)["ok"]
            if ok and start is not None:  # the moving start: q, q̇, q̈, q⃛ at t = 0
                s0 = res.trajectory.sample(np.array([0.0]))[0][: start.shape[0]]
                ok = float(np.abs(s0 - start).max()) <= 1e-9 * (1 + np.abs(start).max())
            reach = [r for r in res.attempts if not r.name.startswith("stage 1")]
            # the NLP's objective at the plan, by the problem's own function (a C attempt
            # records no objective history)
            X0 = start if start is not None else np.vstack([q0, np.zeros((3, robot.dof))])
            obj = (float(problem.objective_fn(res.controls.ravel(),
                                              problem.parameters(X0, tg, T)))
                   if res.success else np.nan)  # fmt: skip
            stats[resolved].append((dt, bool(res.success), ok, obj,
                                    sum(r.iterations for r in reach)))  # fmt: skip
    both = [i for i in range(len(cases)) if stats[True][i][1] and stats[False][i][1]]
    lines = [f"# bench_redundancy: {robot.name}, {a.n} witnessed + {a.n_tight} tight targets,"
             f" seed {a.seed}" + (", codegen=True" if a.codegen else ""), "",
             "| mode | planned | independently ok | median [ms] | p95 [ms] | sum [ms] |"
             " objective sum (both planned) | reach iterations |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for resolved, name in ((False, "stage 1's end first (before)"),
                           (True, "resolved end first (now)")):  # fmt: skip
        s = stats[resolved]
        t = np.array([x[0] for x in s]) * 1e3
        lines.append(f"| {name} | {sum(x[1] for x in s)}/{len(s)} | {sum(x[2] for x in s)} |"
                     f" {np.median(t):.1f} | {np.percentile(t, 95):.1f} | {t.sum():.0f} |"
                     f" {sum(s[i][3] for i in both):.1f} | {sum(x[4] for x in s)} |")  # fmt: skip
    tn = sum(x[0] for x in stats[True])
    tb = sum(x[0] for x in stats[False])
    lines += ["", f"Plan time in sum, now / before: {tn / tb:.2f}; false successes:"
              f" {sum(x[1] and not x[2] for m in stats.values() for x in m)}."]  # fmt: skip
    text = "\n".join(lines) + "\n"
    print(text)
    a.out.mkdir(parents=True, exist_ok=True)
    name = "bench_redundancy_codegen.md" if a.codegen else "bench_redundancy.md"
    (a.out / name).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
