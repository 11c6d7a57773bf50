"""C code generation: a compiled planner (the NLP and its derivatives as C) and the plan as C.

The NLP in C, written once in math. Let x be the controls, p the parameters, and c_1 … c_K the
function calls inside the NLP (the FK/twist at T, RNEA mapped over the constraint points). Stack
their inputs z = z(x, p) and outputs y = c(z); then f = f̃(x, p, z, y), g = g̃(x, p, z, y) are
call-free. With v = (x, z, y), Z' = ∂z/∂x, J_c = blockdiag(∂c/∂z) (one block per point) and
P = dv/dx = [I; Z'; J_c Z']:

    ∇f = Pᵀ ∇_v f̃,    ∂g/∂x = ∂g̃/∂v P,
    ∇²_x (σf + λᵀg) = Pᵀ ∇²_vv ψ P + Z'ᵀ blockdiag(∇²_z (w_jᵀ c(z_j))) Z' + ∇²_x (μᵀ z)
    with ψ = σ f̃ + λᵀ g̃,  w = ∂ψ/∂y,  μ = ∂ψ/∂z + J_cᵀ w.

The per-point Jacobians and Hessians are small SX functions run in a loop (map); only the
call-free rest is unrolled. For the IRB-120 the C is 0.4–2.2 MB and compiles in 2–12 s (-O1),
where CasADi's own expanded derivatives of the same NLPs are 7–64 MB of straight-line C
(reach, 3 points per interval: 24 MB, 90 s at -O0). The values are the same mathematics in
another order of operations: equal to CasADi's to ~1e-15 relative (tests/test_codegen.py).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import CodegenError, InputError
from .problem import Problem, ProblemSpec
from .solvers import NlpsolBackend, gn_hessian

log = logging.getLogger(__name__)

__all__ = ["CompiledBackend", "cache_dir", "compiled_library", "compiled_planner", "generate",
           "nlp_functions", "sampler_source", "stats"]  # fmt: skip

GENERATOR = "casadi-interp-codegen/1"  # bump when the generated C changes meaning
# -fno-thread-jumps: gcc's jump threading over CasADi's per-output null checks is what makes
# -O1 slow on this code (measured: 20 s -> 10 s for the dense structure, same run time);
# -O2 costs 2.5x the compile time for function evaluations within 5 % of -O1.
CFLAGS = ("-O1", "-fno-thread-jumps")
CACHE_ENV = "CASADI_INTERP_CACHE"
NLPSOL_SOLVERS = ("ipopt", "ipopt-lbfgs", "sqp-gn")
stats = {"compiles": 0, "hits": 0, "compile_time": 0.0}  # this process; for tests, benchmarks
_LOADED: dict = {}  # (robot fingerprint, spec, solver, verbose) -> (problem, backend)
_CC_VERSION: dict = {}


# ---- the NLP as compact CasADi functions ------------------------------------------------------
@dataclasses.dataclass
class _Call:
    n: int  # points (map size; 1 for a plain call)
    nz: int  # inputs per point
    ny: int  # outputs per point
    value: ca.Function  # z (nz, n) -> y (ny, n)
    jac: ca.Function  # z -> y, ∂y/∂z blocks (ny, nz·n)
    hess: ca.Function  # z, w (ny, n) -> ∇²_z (wᵀ y) blocks (nz, nz·n)


def _base(F: ca.Function) -> tuple[ca.Function, int]:
    if F.class_name() == "Map" and len(F.get_function()) == 1:
        h = F.get_function(F.get_function()[0])
        return h, F.size2_in(0) // h.size2_in(0)
    return F, 1


def _lift(nlp: dict):
    """Split the NLP at its call nodes: (f̃, g̃ in x, p, z, y), z(x, p), the calls, z and y."""
    x, p, f, g = (nlp[k] for k in "xpfg")
    probe = ca.Function("probe", [x, p], [f, g])
    nodes = [probe.instruction_MX(i) for i in range(probe.n_instructions())
             if probe.instruction_id(i) == ca.OP_CALL]  # fmt: skip
    ids = {c.__hash__(): k for k, c in enumerate(nodes)}
    outputs, seen, stack = {}, set(), [f, g]
    while stack:  # the output nodes of each call, as the graph uses them
        e = stack.pop()
        if e.__hash__() in seen:
            continue
        seen.add(e.__hash__())
        if e.is_output() and e.dep(0).__hash__() in ids:
            outputs[(ids[e.dep(0).__hash__()], e.which_output())] = e
        stack.extend(e.dep(i) for i in range(e.n_dep()))
    calls, old, new, z_parts, zs, ys = [], [], [], [], [], []
    for k, node in enumerate(nodes):
        h, n = _base(node.which_function())
        if not h.is_a("SXFunction"):
            h = h.expand()
        args = [ca.SX.sym(f"z{a}", h.sparsity_in(a)) for a in range(h.n_in())]
        if not all(h.sparsity_in(a).is_dense() for a in range(h.n_in())) or not all(
            h.sparsity_out(b).is_dense() for b in range(h.n_out())
        ):
            raise CodegenError(f"codegen: call {h.name()!r} has sparse arguments (unsupported)")
        zv = ca.vertcat(*[ca.vec(a) for a in args])
        yv = ca.vertcat(*[ca.vec(b) for b in h.call(args)])
        w = ca.SX.sym("w", yv.numel())
        nm = f"ci_{k}_{h.name()}"
        calls.append(_Call(
            n, zv.numel(), yv.numel(),
            ca.Function(f"{nm}_val", [zv], [yv]).map(n),
            ca.Function(f"{nm}_jac", [zv], [yv, ca.jacobian(yv, zv)]).map(n),
            ca.Function(f"{nm}_hess", [zv, w], [ca.hessian(ca.dot(w, yv), zv)[0]]).map(n),
        ))  # fmt: skip
        Z, Y = ca.MX.sym(f"z{k}", zv.numel() * n), ca.MX.sym(f"y{k}", yv.numel() * n)
        zs.append(Z)
        ys.append(Y)

        def rebuild(S, sizes, a, n=n):  # argument a of the call from its flat per-point stack
            per = sum(r * c for r, c in sizes)
            off = sum(r * c for r, c in sizes[:a])
            r, c = sizes[a]
            return ca.horzcat(*[ca.reshape(S[j * per + off : j * per + off + r * c], r, c)
                                for j in range(n)])  # fmt: skip

        isz = [h.size_in(a) for a in range(h.n_in())]
        osz = [h.size_out(b) for b in range(h.n_out())]
        for b in range(h.n_out()):
            if (k, b) in outputs:
                old.append(outputs[(k, b)])
                new.append(rebuild(Y, osz, b))
        for a in range(h.n_in()):
            arg = node.dep(a)
            if not arg.is_constant() and arg.__hash__() not in {o.__hash__() for o in old}:
                old.append(arg)
                new.append(rebuild(Z, isz, a))
        z_parts += [ca.vec(node.dep(a)[:, isz[a][1] * j : isz[a][1] * (j + 1)])
                    for j in range(n) for a in range(h.n_in())]  # fmt: skip
    Z, Y = ca.vertcat(*zs), ca.vertcat(*ys)
    ft, gt = ca.graph_substitute([f, g], old, new)
    is_out = [o.is_output() for o in old]
    z = ca.vertcat(*ca.graph_substitute(z_parts, [o for o, i in zip(old, is_out) if i],
                                        [v for v, i in zip(new, is_out) if i]))  # fmt: skip
    if ca.depends_on(z, Y):
        raise CodegenError("codegen: a call's inputs depend on other calls' outputs (unsupported)")
    return x, p, ft, gt, z, Z, Y, calls


def _sx(name: str, inputs: list, outputs: list) -> ca.Function:
    """Expanded to SX with common subexpressions merged (less C, same values)."""
    f = ca.Function(name, inputs, outputs).expand()
    s = f.sx_in()
    out = f.call(s)
    return ca.Function(name, s, ca.cse(out) if hasattr(ca, "cse") else out)


def nlp_functions(problem: Problem, solver: str = "ipopt") -> dict[str, ca.Function]:
    """The functions ``casadi.nlpsol(name, plugin, "lib.so")`` loads for ``solver``, named and
    shaped as CasADi's own (``nlp``, ``nlp_grad_f``, ``nlp_jac_g``, ``nlp_hess_l``, …), plus
    ``ci_loss`` (eq. 12, for the loss history) and, for "sqp-gn", ``ci_gn_hess``."""
    x, p, ft, gt, z, Z, Y, calls = _lift(problem.nlp)
    nx, nz, ng = x.numel(), z.numel(), gt.numel()
    v = ca.vertcat(x, Z, Y)
    sf, sg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    psi = sf * ft + ca.dot(sg, gt)
    mu = ca.MX.sym("mu", nz)
    states = _sx("ci_states", [x, p], [z, ca.jacobian(z, x)])
    fg = _sx("ci_fg", [x, p, Z, Y], [ft, gt])
    grad = _sx("ci_grad", [x, p, Z, Y], [ft, ca.gradient(ft, v)])
    jac = _sx("ci_jac", [x, p, Z, Y], [gt, ca.jacobian(gt, v)])
    hess = _sx("ci_hess", [x, p, Z, Y, sf, sg], [ca.hessian(psi, v)[0]])
    z_curv = ca.hessian(ca.dot(mu, z), x)[0]  # zero: the states are affine in x (eq. 9)
    z_hess = _sx("ci_states_hess", [x, p, mu], [z_curv]) if z_curv.nnz() else None
    adj_p = ca.Function("ci_adj_p", [x, p, Z, Y, sf, sg, mu],
                        [ca.gradient(psi, p) + ca.gradient(ca.dot(mu, z), p)])  # fmt: skip

    X, P = ca.MX.sym("x", nx), ca.MX.sym("p", p.numel())
    LF, LG = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    zv, Zx = states(X, P)
    zk, y0, y1, J, o = [], [], [], [], 0
    for c in calls:
        zk.append(ca.reshape(zv[o : o + c.n * c.nz], c.nz, c.n))
        o += c.n * c.nz
        y0.append(ca.vec(c.value(zk[-1])))
        yk, Jk = c.jac(zk[-1])
        y1.append(ca.vec(yk))
        J += [Jk[:, j * c.nz : (j + 1) * c.nz] for j in range(c.n)]
    Y0, Y1, Jc = ca.vertcat(*y0), ca.vertcat(*y1), ca.diagcat(*J)
    Pm = ca.vertcat(ca.DM.eye(nx), Zx, ca.mtimes(Jc, Zx))

    def pull(d):  # Pᵀ d = d_x + Z'ᵀ (d_z + J_cᵀ d_y), structurally zero blocks skipped
        dx, dz, dy = d[:nx, :], d[nx : nx + nz, :], d[nx + nz :, :]
        if dy.nnz():
            dz = dz + ca.mtimes(Jc.T, dy)
        return dx + ca.mtimes(Zx.T, dz) if dz.nnz() else dx

    f0, g0 = fg(X, P, zv, Y0)
    f1, df = grad(X, P, zv, Y0)
    g1, dg = jac(X, P, zv, Y1)
    dpsi = LF * df + ca.mtimes(dg.T, LG)  # ∇_v ψ
    w = dpsi[nx + nz :]
    muv = dpsi[nx : nx + nz] + ca.mtimes(Jc.T, w)
    H = ca.mtimes(Pm.T, ca.mtimes(hess(X, P, zv, Y1, LF, LG), Pm))
    W, o = [], 0
    for c, zc in zip(calls, zk):
        Wk = c.hess(zc, ca.reshape(w[o : o + c.n * c.ny], c.ny, c.n))
        o += c.n * c.ny
        W += [Wk[:, j * c.nz : (j + 1) * c.nz] for j in range(c.n)]
    H = H + ca.mtimes(Zx.T, ca.mtimes(ca.diagcat(*W), Zx))
    if z_hess is not None:
        H = H + z_hess(X, P, muv)
    grad_f, jac_g = pull(df), pull(dg.T).T
    xp, xpl = ["x", "p"], ["x", "p", "lam_f", "lam_g"]

    def fn(name, i, o, names_in, names_out):
        return ca.Function(name, i, o, names_in, names_out)

    out = {
        "nlp": fn("nlp", [X, P], [f0, g0], xp, ["f", "g"]),
        "nlp_grad": fn(
            "nlp_grad",
            [X, P, LF, LG],
            [f0, g0, pull(dpsi), adj_p(X, P, zv, Y1, LF, LG, muv)],
            xpl,
            ["f", "g", "grad_gamma_x", "grad_gamma_p"],
        ),
        "ci_loss": fn("ci_loss", [X, P], [problem.loss_fn(X, P)], xp, ["loss"]),
    }
    if solver.startswith("ipopt"):
        out["nlp_f"] = fn("nlp_f", [X, P], [f0], xp, ["f"])
        out["nlp_g"] = fn("nlp_g", [X, P], [g0], xp, ["g"])
        out["nlp_grad_f"] = fn("nlp_grad_f", [X, P], [f1, grad_f], xp, ["f", "grad_f_x"])
        out["nlp_jac_g"] = fn("nlp_jac_g", [X, P], [g1, jac_g], xp, ["g", "jac_g_x"])
        if solver == "ipopt":
            out["nlp_hess_l"] = fn("nlp_hess_l", [X, P, LF, LG], [ca.triu(H)], xpl,
                                   ["triu_hess_gamma_x_x"])  # fmt: skip
    else:  # sqpmethod
        out["nlp_fg"] = fn("nlp_fg", [X, P], [f0, g0], xp, ["f", "g"])
        out["nlp_jac_fg"] = fn("nlp_jac_fg", [X, P], [f1, grad_f, g1, jac_g], xp,
                               ["f", "grad_f_x", "g", "jac_g_x"])  # fmt: skip
        if solver == "sqp-gn":  # the solver's own Hessian (solvers.gn_hessian), compiled
            out["ci_gn_hess"] = fn(
                "ci_gn_hess",
                [X, P, LF, LG],
                [gn_hessian(problem)(X, P, LF, LG)],
                xpl,
                ["hess_gamma_x_x"],
            )
        else:
            out["nlp_hess_l"] = fn("nlp_hess_l", [X, P, LF, LG], [H], xpl, ["hess_gamma_x_x"])
    return out


def _write_c(functions, folder: Path, name: str, header: bool = False) -> list[Path]:
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": header})
    for f in functions:
        cg.add(f)
    cg.generate(str(folder) + os.sep)
    return [folder / f"{name}.c"] + ([folder / f"{name}.h"] if header else [])


# ---- compiler and cache -----------------------------------------------------------------------
def _compiler() -> list[str]:
    raw = os.environ.get("CC", "").strip()
    cmd = shlex.split(raw) if raw else ["gcc"]
    exe = shutil.which(cmd[0]) if cmd else None
    if exe is None and not raw:
        cmd, exe = ["cc"], shutil.which("cc")
    if exe is None:
        where = f"$CC = {raw!r} was not found" if raw else "neither 'gcc' nor 'cc' is on PATH"
        raise CodegenError(f"no C compiler: {where}; install gcc or set CC to a C compiler")
    return [exe, *cmd[1:]]


def _compiler_version(cc: list[str]) -> str:
    key = tuple(cc)
    if key not in _CC_VERSION:
        try:
            r = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired) as e:
            raise CodegenError(f"C compiler {cc[0]!r} cannot run: {e}") from e
        if r.returncode != 0:
            raise CodegenError(f"C compiler {cc[0]!r} --version failed: {r.stderr.strip()[-500:]}")
        _CC_VERSION[key] = (r.stdout.strip().splitlines() or [""])[0]
    return _CC_VERSION[key]


def cache_dir() -> Path:
    """``$CASADI_INTERP_CACHE``, else ``~/.cache/casadi_interp`` (created)."""
    env = os.environ.get(CACHE_ENV)
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache")
    path = (base if env else base / "casadi_interp").expanduser()
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError(13, "Permission denied")
    except OSError as e:
        raise CodegenError(
            f"cache directory {str(path)!r} is not writable ({e.strerror}); set {CACHE_ENV} to a"
            " writable folder"
        ) from e
    return path


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _key(problem: Problem, solver: str, cc_version: str) -> str:
    x, p, f, g = (problem.nlp[k] for k in "xpfg")
    X, P = ca.MX.sym("x", x.sparsity()), ca.MX.sym("p", p.sparsity())  # Opti numbers its symbols
    graph = ca.Function("nlp", [X, P], ca.graph_substitute([f, g], [x, p], [X, P])).serialize()
    fields = {
        "generator": GENERATOR, "robot": problem.robot.fingerprint,
        "spec": dataclasses.asdict(problem.spec), "solver": solver, "casadi": ca.__version__,
        "cc_version": cc_version, "cflags": list(CFLAGS),  # which compiler, not where
        "nlp": hashlib.sha256(graph.encode()).hexdigest(),  # a changed formulation rebuilds
    }  # fmt: skip
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()


def _verified(entry: Path, key: str) -> Path | None:
    """The entry's library if its manifest matches the files; a bad entry is deleted."""
    if not entry.exists():
        return None
    try:
        man = json.loads((entry / "manifest.json").read_text())
        if man.get("key") != key:
            raise ValueError("key mismatch")
        for name, meta in man["files"].items():
            f = entry / name
            if f.stat().st_size != meta["size"] or _sha256(f) != meta["sha256"]:
                raise ValueError(f"{name} does not match its manifest")
        return entry / man["library"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        log.warning("codegen cache entry %s is stale or corrupt (%s): rebuilding", entry, e)
        shutil.rmtree(entry, ignore_errors=True)
        return None


def _compile(cc: list[str], source: Path, library: Path) -> float:
    cmd = [*cc, "-fPIC", "-shared", *CFLAGS, source.name, "-o", library.name, "-lm"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=source.parent, capture_output=True, text=True, timeout=900)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise CodegenError(f"C compiler {cc[0]!r} failed to run on {source}: {e}") from e
    if r.returncode != 0:
        tail = "\n".join(r.stderr.strip().splitlines()[-15:])[-2000:]
        raise CodegenError(f"compiling {source.name} failed ({shlex.join(cmd)}):\n{tail}")
    return time.perf_counter() - t0


def compiled_library(problem: Problem, solver: str = "ipopt") -> Path:
    """The shared library of ``problem``'s NLP for ``solver``, compiled once per structure
    (cache: ``$CASADI_INTERP_CACHE`` or ``~/.cache/casadi_interp``) and verified on every use."""
    if solver not in NLPSOL_SOLVERS:
        raise CodegenError(f"codegen: solver {solver!r} has no compiled form; valid:"
                           f" {list(NLPSOL_SOLVERS)}")  # fmt: skip
    cc = _compiler()
    cc_version = _compiler_version(cc)
    key = _key(problem, solver, cc_version)
    root = cache_dir()
    entry = root / key
    lib = _verified(entry, key)
    if lib is not None:
        stats["hits"] += 1
        return lib
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=root))
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r} is not writable ({e.strerror})") from e
    try:
        log.info("compiling the %s NLP (%s) to C: once per structure", solver, problem.spec)
        (src,) = _write_c(nlp_functions(problem, solver).values(), tmp, "nlp")
        library = tmp / f"libnlp-{tmp.name[7:]}.so"  # unique: a rebuilt entry is a new file
        seconds = _compile(cc, src, library)
        files = {f.name: {"size": f.stat().st_size, "sha256": _sha256(f)} for f in (src, library)}
        manifest = {
            "key": key,
            "library": library.name,
            "files": files,
            "solver": solver,
            "spec": dataclasses.asdict(problem.spec),
            "robot": problem.robot.name,
            "casadi": ca.__version__,
            "cc": cc_version,
            "cflags": list(CFLAGS),
            "compile_time": seconds,
            "created": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1))
        stats["compiles"] += 1
        stats["compile_time"] += seconds
        log.info("compiled %s in %.1f s", library.name, seconds)
        try:
            os.rename(tmp, entry)  # atomic; fails if another process got there first
        except OSError:
            lib = _verified(entry, key)
            if lib is not None:  # theirs is as good as ours
                return lib
            os.rename(tmp, entry)
        return entry / library.name
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r}: cannot write ({e})") from e
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---- the compiled planner ---------------------------------------------------------------------
class _LibraryProblem:
    """The problem as the backend sees it, with the loss (for the history) from the library."""

    def __init__(self, problem: Problem, library: Path):
        self._problem = problem
        self.loss_fn = ca.external("ci_loss", str(library))

    def __getattr__(self, name):
        return getattr(self._problem, name)


class CompiledBackend(NlpsolBackend):
    """:class:`~casadi_interp.solvers.NlpsolBackend` with the same options, whose solver loads
    the NLP and its derivatives from the compiled library instead of building them."""

    def __init__(self, problem: Problem, library: Path, solver: str, verbose: bool = False):
        if "_nlpsol" not in vars(NlpsolBackend):
            raise CodegenError("solvers.NlpsolBackend lacks the _nlpsol hook codegen needs")
        self.library = Path(library)
        super().__init__(_LibraryProblem(problem, self.library), solver, verbose=verbose)

    def _nlpsol(self, plugin: str, opts: dict) -> ca.Function:
        opts = {k: v for k, v in opts.items() if k != "expand"}  # nothing left to expand
        if "hess_lag" in opts:
            opts["hess_lag"] = ca.external("ci_gn_hess", str(self.library))
        try:
            return ca.nlpsol("nlp", plugin, str(self.library), opts)
        except RuntimeError as e:
            raise CodegenError(f"cannot load the compiled NLP {self.library}: {e}") from e


def _compiled_built(robot, spec: ProblemSpec, solver: str, verbose: bool):
    """Planner builder: the problem and a solver on its compiled C, once per process."""
    key = (robot.fingerprint, spec, solver, verbose)
    if key in _LOADED:
        problem, backend = _LOADED[key]
        return problem, backend, 0.0
    t0 = time.perf_counter()
    problem = Problem(robot, spec)
    backend = CompiledBackend(problem, compiled_library(problem, solver), solver, verbose)
    _LOADED[key] = (problem, backend)
    return problem, backend, time.perf_counter() - t0


def compiled_planner(robot, order: int = 4, intervals: int = 6, formulation: str = "reach",
                     constraint_points: int | None = None, solver: str = "ipopt",
                     smoothness: str = "jerk", verbose: bool = False):  # fmt: skip
    """A :class:`~casadi_interp.Planner` whose NLPs run as compiled C (``plan(codegen=True)``).

    Same arguments and results as ``Planner``; each structure is compiled on first use (seconds)
    and loaded from the cache after. Raises CodegenError without a C compiler, on a failed
    compile, or an unwritable cache."""
    from .planner import Planner

    if solver not in NLPSOL_SOLVERS:
        raise CodegenError(f"codegen: solver {solver!r} has no compiled form (it does not run"
                           f" on casadi.nlpsol); valid: {list(NLPSOL_SOLVERS)}")  # fmt: skip
    return Planner(robot, order, intervals, formulation, constraint_points, solver, smoothness,
                   verbose, builder=_compiled_built)  # fmt: skip


# ---- the plan as dependency-free C ------------------------------------------------------------
def _c(v: float) -> str:
    s = f"{v:.17g}"
    return s if any(ch in s for ch in ".en") else s + ".0"


def _c_array(name: str, a: np.ndarray, per_line: int) -> str:
    vals = [_c(float(v)) for v in np.asarray(a, float).ravel()]
    rows = [", ".join(vals[i : i + per_line]) for i in range(0, len(vals), per_line)]
    return f"const double {name}[{len(vals)}] = {{\n    " + ",\n    ".join(rows) + "\n};\n"


_HEADER = """\
/* casadi_interp_traj.h: the plan {what}, generated by casadi_interp.
 * Exact piecewise polynomial of an order-CI_ORDER integrator chain with a piecewise-constant
 * CI_ORDER-th derivative per interval (paper eqs. 3-4 at the knots, 14-15 inside).
 * Dependency-free C99 (only <math.h>). */
#ifndef CASADI_INTERP_TRAJ_H
#define CASADI_INTERP_TRAJ_H

#ifdef __cplusplus
extern "C" {{
#endif

#define CI_DOF {dof}
#define CI_ORDER {order}
#define CI_INTERVALS {intervals}
#define CI_DURATION {duration} /* [s] */

/* The planned controls q^(CI_ORDER), CI_INTERVALS x CI_DOF, and start state (q, qd, ...),
 * CI_ORDER x CI_DOF, both row-major [SI units]. */
extern const double ci_traj_controls[CI_INTERVALS * CI_DOF];
extern const double ci_traj_start[CI_ORDER * CI_DOF];

/* q, qd, ..., q^(CI_ORDER) at time t [s] (clamped to [0, CI_DURATION]) into out,
 * (CI_ORDER + 1) x CI_DOF row-major. Returns 0; 1 if t is not finite; 2 on a null pointer. */
int ci_traj_sample(const double *controls, const double *start, double t, double *out);

#ifdef __cplusplus
}}
#endif

#endif /* CASADI_INTERP_TRAJ_H */
"""

_SOURCE = """\
/* casadi_interp_traj.c: the plan {what}, generated by casadi_interp. See the header. */
#include <math.h>

#include "casadi_interp_traj.h"

{controls}
{start}
/* coef[p] = s^p / p!, p = 0..CI_ORDER (as casadi_interp.integrator.taylor_matrices) */
static void ci_taylor(double s, double *coef) {{
    double fact = 1.0;
    int p;
    for (p = 0; p <= CI_ORDER; ++p) {{
        if (p > 0) fact *= (double)p;
        coef[p] = pow(s, (double)p) * (1.0 / fact);
    }}
}}

int ci_traj_sample(const double *controls, const double *start, double t, double *out) {{
    const double dt = CI_DURATION / (double)CI_INTERVALS;
    double x[CI_ORDER * CI_DOF], next[CI_ORDER * CI_DOF], coef[CI_ORDER + 1];
    double s, acc;
    int i, idx, r, c, j, d, p;
    if (!controls || !start || !out) return 2;
    if (!isfinite(t)) return 1;
    if (t < 0.0) t = 0.0;
    if (t > CI_DURATION) t = CI_DURATION;
    /* the interval: the last knot i*dt <= t, i <= CI_INTERVALS - 1 */
    idx = 0;
    for (i = 1; i < CI_INTERVALS; ++i)
        if ((double)i * dt <= t) idx = i;
    /* knot states by the exact transition x_(i+1) = A(dt) x_i + B(dt) u_i (eqs. 3-4) */
    for (i = 0; i < CI_ORDER * CI_DOF; ++i) x[i] = start[i];
    ci_taylor(dt, coef);
    for (i = 0; i < idx; ++i) {{
        for (r = 0; r < CI_ORDER; ++r)
            for (j = 0; j < CI_DOF; ++j) {{
                acc = 0.0;
                for (c = 0; c < CI_ORDER; ++c)
                    acc += (c >= r ? coef[c - r] : 0.0) * x[c * CI_DOF + j];
                next[r * CI_DOF + j] = acc + coef[CI_ORDER - r] * controls[i * CI_DOF + j];
            }}
        for (r = 0; r < CI_ORDER * CI_DOF; ++r) x[r] = next[r];
    }}
    /* inside the interval, Horner on the Taylor polynomial (eqs. 14-15) */
    s = t - (double)idx * dt;
    for (j = 0; j < CI_DOF; ++j) {{
        const double u = controls[idx * CI_DOF + j];
        out[CI_ORDER * CI_DOF + j] = u;
        for (d = CI_ORDER - 1; d >= 0; --d) {{
            acc = u;
            for (p = CI_ORDER - d; p >= 1; --p)
                acc = (d + p - 1 < CI_ORDER ? x[(d + p - 1) * CI_DOF + j] : u)
                      + acc * (s / (double)p);
            out[d * CI_DOF + j] = acc;
        }}
    }}
    return 0;
}}
"""


def sampler_source(trajectory, what: str = "") -> tuple[str, str]:
    """(header, source) of the dependency-free C99 sampler with ``trajectory`` baked in."""
    n, k, m = trajectory.order, trajectory.intervals, trajectory.dof
    fmt = dict(what=what, dof=m, order=n, intervals=k, duration=_c(trajectory.duration))
    header = _HEADER.format(**fmt)
    source = _SOURCE.format(**fmt, controls=_c_array("ci_traj_controls", trajectory.controls, m),
                            start=_c_array("ci_traj_start", trajectory.start, m))  # fmt: skip
    return header, source


_MAKEFILE = """\
# Builds the generated C of this plan (casadi_interp): the sampler object, the robot's
# functions (fk, jacobian, inverse_dynamics) and the NLP's derivative functions as shared
# libraries. Load the libraries with casadi.external(name, "lib….so") or link them.
CC ?= cc
STRICT = -std=c99 -Wall -Wextra -Werror -O2

all: casadi_interp_traj.o libcasadi_interp_robot.so libcasadi_interp_nlp.so

casadi_interp_traj.o: casadi_interp_traj.c casadi_interp_traj.h
\t$(CC) $(STRICT) -fPIC -c casadi_interp_traj.c -o $@

libcasadi_interp_robot.so: casadi_interp_robot.c casadi_interp_robot.h
\t$(CC) -fPIC -shared -O2 casadi_interp_robot.c -o $@ -lm

libcasadi_interp_nlp.so: casadi_interp_nlp.c casadi_interp_nlp.h
\t$(CC) -fPIC -shared {nlp_flags} casadi_interp_nlp.c -o $@ -lm

clean:
\trm -f casadi_interp_traj.o libcasadi_interp_robot.so libcasadi_interp_nlp.so

.PHONY: all clean
"""


def _writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as e:
        raise CodegenError(f"output directory {str(out)!r} is not writable ({e.strerror})") from e


def generate(result, out_dir) -> list[Path]:
    """Write the plan ``result`` as C to ``out_dir`` (see api.md "Generated C"): the sampler
    ``casadi_interp_traj.{h,c}``, the robot's FK/Jacobian/RNEA ``casadi_interp_robot.{h,c}``,
    the NLP's derivative functions ``casadi_interp_nlp.{h,c}``, a ``Makefile`` and ``plan.json``.
    Every file is written atomically. Returns the paths written."""
    from .results import atomic_write

    out = Path(out_dir)
    _writable(out)
    robot, info = result.robot, dict(result.problem)
    spec_fields = (result.extras or {}).get("final_spec") or {
        f: info[f] for f in ("order", "intervals", "formulation", "constraint_points", "smoothness")
    }
    solver = info.get("solver", "ipopt")
    what = f"for robot {robot.name!r} (T = {result.trajectory.duration:g} s)"
    header, source = sampler_source(result.trajectory, what)
    texts = {"casadi_interp_traj.h": header, "casadi_interp_traj.c": source,
             "Makefile": _MAKEFILE.format(nlp_flags=" ".join(CFLAGS))}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        sym = robot.symbolic
        paths = _write_c([sym["fk"], sym["jacobian"], sym["inverse_dynamics"]], Path(tmp),
                         "casadi_interp_robot", header=True)  # fmt: skip
        problem = Problem(robot, ProblemSpec(**spec_fields))
        funcs = nlp_functions(problem, solver if solver in NLPSOL_SOLVERS else "ipopt")
        paths += _write_c(funcs.values(), Path(tmp), "casadi_interp_nlp", header=True)
        texts.update({f.name: f.read_text() for f in paths})
    written = []
    try:
        for name, text in texts.items():
            atomic_write(out / name, text)
            written.append(out / name)
        result.save(out / "plan.json")
    except (InputError, OSError) as e:
        raise CodegenError(f"output directory {str(out)!r}: cannot write ({e})") from e
    return [*written, out / "plan.json"]
