"""The NLP as compact CasADi functions: per-point derivative blocks instead of unrolled SX.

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
another order of operations: equal to CasADi's to ~1e-15 relative (tests/test_codegen_lift.py).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import casadi as ca

from ..errors import CodegenError
from ..nlp.hessian import gn_hessian
from ..nlp.problem import Problem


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
        if solver == "sqp-gn":  # the solver's own Hessian (nlp.hessian.gn_hessian), compiled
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


def write_c(functions, folder: Path, name: str, header: bool = False) -> list[Path]:
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": header})
    for f in functions:
        cg.add(f)
    cg.generate(str(folder) + os.sep)
    return [folder / f"{name}.c"] + ([folder / f"{name}.h"] if header else [])


