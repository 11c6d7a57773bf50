"""The ``codegen`` and ``cache`` commands: C code of a planned problem, the compiled-NLP cache."""

from __future__ import annotations

import os

from ..compiled import cache
from ..errors import CodegenError
from ..problem_file.load import load_problem
from .run_plan import plan_with_status


def cmd_codegen(args, status) -> int:
    try:  # the C compiler path: loaded only for this command
        from .. import codegen
    except ImportError as e:
        raise CodegenError(
            f"code generation is not available: casadi_interp.codegen cannot be imported ({e})"
        ) from e
    if not hasattr(codegen, "generate"):
        raise CodegenError("code generation is not available: casadi_interp.codegen has no"
                           " generate()")  # fmt: skip
    prob = load_problem(args.problem)
    res = plan_with_status(prob.robot, prob.target, prob.duration, dict(prob.plan_kwargs),
                           args.verbose, status)  # fmt: skip
    status(f"generating C into {args.out} …")
    codegen.generate(res, args.out, planner=getattr(args, "planner", False))
    status.clear()
    print(res.summary())
    print(f"wrote C sources, header and Makefile to {args.out}")
    return 0


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"  # pragma: no cover


def cmd_cache(args, status) -> int:
    if args.action == "info":
        info = cache.cache_info()
        src = f"${cache.CACHE_ENV}" if os.environ.get(cache.CACHE_ENV) else "default"
        made = "" if info["exists"] else ", not created yet"
        print(f"location: {info['location']} ({src}{made})")
        print(f"entries: {info['entries']} compiled NLP(s)")
        print(f"size: {_bytes(info['bytes'])}")
    else:
        n, size = cache.clear_cache()
        print(f"removed {n} cache entr{'y' if n == 1 else 'ies'} ({_bytes(size)}) from"
              f" {cache.cache_location()}")  # fmt: skip
    return 0
