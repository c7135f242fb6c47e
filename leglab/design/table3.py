"""Table III in consistent physics: per phi10 row, the widest dphi10 range meeting Eq. 10.

For each row phi10 the other axes (Td, te, s, phi_m and any opt-in axis of the space) are taken
from candidate combinations: the paper's two (Td 0.14 / te 0.2 / s 0.947 and 0.15 / 0.21 / 0.924,
phi_m 20 deg), the best stance's, and those of the feasible searched stances nearest the row.
Each combination is planned over a dphi10 grid (the space's dphi10 bounds, 0.05 rad/s step);
the longest run of feasible grid points is its range, the widest combination's edges are then
bisected to 1e-3 rad/s. A row with no feasible point is closed: its best margin names the
binding predicate and when it binds, and the smallest mu_s or phi10 change that opens it is
given (the mu_s from the points that meet every other predicate).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from leglab.design.search import Evaluator, SearchResult
from leglab.model import consistent
from leglab.paper.tables import TABLE3
from leglab.stance import eq10, planner

PAPER_COMBOS = ({"plan.Td": 0.14, "plan.te": 0.2, "plan.s": 0.947, "plan.phi_m_deg": 20.0},
                {"plan.Td": 0.15, "plan.te": 0.21, "plan.s": 0.924, "plan.phi_m_deg": 20.0})
D_STEP = 0.05
N_NEAR = 12  # feasible searched combinations per row, nearest in phi10 (best margin first)
BISECT = 6


def paper_ranges() -> dict[float, list[tuple[float, float, float, tuple[float, float]]]]:
    out: dict[float, list] = {}
    for td, te, s, phi10, rng in TABLE3:
        out.setdefault(float(phi10), []).append((td, te, s, rng))
    return out


def longest_run(ok: np.ndarray) -> tuple[int, int]:
    """(start, stop) of the longest run of True (stop exclusive); (0, 0) if none."""
    best, cur = (0, 0), None
    for i, v in enumerate(list(ok) + [False]):
        if v and cur is None:
            cur = i
        elif not v and cur is not None:
            if i - cur > best[1] - best[0]:
                best = (cur, i)
            cur = None
    return best


def touchdown_ratio(p, phi10_deg, dphi10) -> np.ndarray:
    """|Ff| / Fn at t = 0 of the plan (inf where Fn <= 0), for arrays of (phi10 [deg], dphi10 [rad/s]).

    At touch-down the forcing F0 sin(w t) vanishes, so phi''(0) = -w0^2 phi0 (w0 = pi / (Td s)): with
    phi0 = 0 the state (q, q', q'') at t = 0, hence the GRF, depends on phi10, dphi10, Eq. 11 and
    dphi0 only, whatever Td, te, s and phi_m; with phi0 != 0 it depends on Td and s through w0
    (docs/design.md sec. 8: look at t = 0 first).
    """
    phi10, dphi10 = np.broadcast_arrays(np.deg2rad(np.asarray(phi10_deg, float)), np.asarray(dphi10, float))
    state = planner.stance_state(p, 0.0, phi10, dphi10, with_k=False)
    ff, fn = consistent.grf(p, state.q, state.qd, state.qdd)
    return eq10.friction_ratio(ff, fn)


def _closed_at_touchdown(result: SearchResult, rows: list[float]) -> dict[float, float]:
    """Rows whose touch-down friction ratio exceeds the largest mu_s for every dphi10 of the space
    (so no Td, te, s, phi_m opens them): row -> the smallest touch-down ratio. Valid only when
    nothing that moves the t = 0 state (phi0, dphi0, Eq. 11) is an axis and phi0 = 0."""
    sp = result.space
    if any(k.startswith(("plan.phi0_deg", "plan.dphi0", "plan.phi2_coeffs_deg")) for k in sp.keys) or sp.value("plan.phi0_deg") != 0:
        return {}
    p = sp.base.replace(plan={k.split(".", 1)[1]: v for k, v in sp.fixed if k.startswith("plan.") and "[" not in k})
    mu_max = sp.axes[sp.keys.index("plan.mu_s")].high if "plan.mu_s" in sp.keys else float(sp.value("plan.mu_s"))
    ax = sp.axes[sp.keys.index("plan.dphi10")]
    d = np.linspace(ax.low, ax.high, 4001)
    out = {}
    for r in rows:
        rmin = float(np.min(touchdown_ratio(p, r, d)))
        if rmin >= mu_max:
            out[r] = rmin
    return out


def _combos(result: SearchResult, row: float, near: int = N_NEAR) -> list[np.ndarray]:
    keys = result.space.keys
    base = result.best_x.copy()
    combos = [base.copy()]
    for pc in PAPER_COMBOS:
        c = base.copy()
        for k, v in pc.items():
            if k in keys:
                c[keys.index(k)] = min(max(v, result.space.axes[keys.index(k)].low), result.space.axes[keys.index(k)].high)
        for k in keys:  # opt-in axes at the paper's own values (the base parameter set)
            if k not in pc and k not in ("plan.phi10_deg", "plan.dphi10"):
                c[keys.index(k)] = np.clip(result.space.value(k), result.space.axes[keys.index(k)].low,
                                           result.space.axes[keys.index(k)].high)
        combos.append(c)
    i_phi = keys.index("plan.phi10_deg")
    ok = result.feasible & result.searched()
    idx = np.flatnonzero(ok)
    if idx.size:
        dist = np.abs(result.x[idx, i_phi] - row)
        order = idx[np.lexsort((-result.metrics["margin"][idx], np.round(dist, 0)))]
        for i in order[:near]:
            combos.append(result.x[i].copy())
    return combos


def analyse(result: SearchResult, runner: Callable, rows: list[float] | None = None) -> list[dict[str, Any]]:
    """Per row: the widest plan range and its combination, or why the row is closed."""
    keys = result.space.keys
    if "plan.phi10_deg" not in keys or "plan.dphi10" not in keys:
        return []
    i_phi, i_d = keys.index("plan.phi10_deg"), keys.index("plan.dphi10")
    ax_d = result.space.axes[i_d]
    lo_phi, hi_phi = result.space.axes[i_phi].low, result.space.axes[i_phi].high
    if rows is None:
        rows = [float(r) for r in np.arange(np.ceil(lo_phi), np.floor(hi_phi) + 1)]
    grid = np.round(np.arange(ax_d.low, ax_d.high + 1e-9, D_STEP), 10)
    pts, owner = [], []
    row_combos = {}
    shut = _closed_at_touchdown(result, rows)
    for r in rows:
        row_combos[r] = _combos(result, r, 0 if r in shut else N_NEAR)
        for ci, c in enumerate(row_combos[r]):
            x = np.repeat(c[None], grid.size, axis=0)
            x[:, i_phi], x[:, i_d] = r, grid
            pts.append(x)
            owner += [(r, ci)] * grid.size
    ev = Evaluator(result.space, result.budget, runner)
    m = ev(np.concatenate(pts), "table3")
    mu = np.asarray(result.space.value("plan.mu_s", np.concatenate(pts).T), float) * np.ones(len(owner))
    out = []
    pos = 0
    for r in rows:
        best = None
        n = len(row_combos[r]) * grid.size
        sl = slice(pos, pos + n)
        for ci, c in enumerate(row_combos[r]):
            g = slice(pos + ci * grid.size, pos + (ci + 1) * grid.size)
            ok = m["margin"][g] > 0
            a, b = longest_run(ok)
            if b > a and (best is None or b - a > best["n"]):
                best = {"combo": c, "n": b - a, "lo_i": a, "hi_i": b - 1}
        rec: dict[str, Any] = {"phi10_deg": r, "combos_tried": len(row_combos[r]), "points": n}
        if best is not None:
            rec.update({"open": True, "combo": {k: float(v) for k, v in zip(keys, best["combo"])
                                                if k not in ("plan.phi10_deg", "plan.dphi10")},
                        "grid_range": [float(grid[best["lo_i"]]), float(grid[best["hi_i"]])],
                        "_edges": (best["lo_i"], best["hi_i"]), "_combo": best["combo"]})
        else:
            j = pos + int(np.argmax(m["margin"][sl]))
            others = np.min([m[f"margin_{k}"][sl] for k in ("height_return", "normal_force", "forward_velocity")], axis=0)
            k_ok = m["binding"][sl] != "k_positive"
            need = (mu[sl] - m["margin_friction"][sl])[(others > 0) & k_ok]
            rec.update({"open": False, "best_margin": float(m["margin"][j]), "binding": str(m["binding"][j]),
                        "binding_t": float(m["binding_t"][j]),
                        "best_point": {k: float(v) for k, v in zip(keys, np.concatenate(pts)[j])},
                        "mu_s_needed": float(need.min()) if need.size else None})
            if r in shut:
                rec["touchdown_ratio_min"] = shut[r]
        out.append(rec)
        pos += n
    _bisect_edges(result, runner, out, grid, i_phi, i_d)
    open_rows = [o["phi10_deg"] for o in out if o["open"]]
    for o in out:
        if not o["open"] and open_rows:
            o["nearest_open_phi10_deg"] = min(open_rows, key=lambda r: abs(r - o["phi10_deg"]))
    return out


def _bisect_edges(result: SearchResult, runner, rows: list[dict], grid, i_phi: int, i_d: int) -> None:
    """Refine each open row's range edges between the last feasible and first infeasible grid value."""
    todo = []
    for o in rows:
        if not o["open"]:
            continue
        a, b = o["_edges"]
        # (inside, outside) pairs; an edge at the grid's end stays there
        o["range"] = [float(grid[a]), float(grid[b])]
        if a > 0:
            todo.append((o, 0, grid[a], grid[a - 1]))
        if b < grid.size - 1:
            todo.append((o, 1, grid[b], grid[b + 1]))
    if not todo:
        return
    inside = np.array([t[2] for t in todo], float)
    outside = np.array([t[3] for t in todo], float)
    ev = Evaluator(result.space, result.budget, runner)
    for _ in range(BISECT):
        mid = 0.5 * (inside + outside)
        x = np.stack([t[0]["_combo"] for t in todo]).copy()
        x[:, i_phi] = [t[0]["phi10_deg"] for t in todo]
        x[:, i_d] = mid
        ok = ev(x, "table3")["margin"] > 0
        inside = np.where(ok, mid, inside)
        outside = np.where(ok, outside, mid)
    for (o, side, _, _), v in zip(todo, inside):
        o["range"][side] = float(v)


def paper_text(phi10: float) -> str:
    rows = paper_ranges().get(float(phi10), [])
    return "; ".join(f"[{lo:+.2f}, {hi:+.2f}] (Td {td}, te {te}, s {s})" for td, te, s, (lo, hi) in rows) or "-"


def render_table3(rows: list[dict[str, Any]], doc: dict[str, Any]) -> str:
    """table3_consistent.md: each row's widest range (plan and MuJoCo on frictional ground) beside the paper's."""
    mu = (doc.get("space", {}).get("fixed", {}) or {}).get("plan.mu_s")
    lines = ["# Table III in consistent physics", "",
             "For each phi10 row: the dphi10 range [rad/s] meeting Eq. 10 in the consistent plan, at the (Td, te, s, phi_m) "
             "that make it widest among the combinations tried (the paper's two, the best stance's and the nearest feasible "
             f"searched stances'; dphi10 grid step {D_STEP} rad/s, edges bisected to 1e-3), and the part of it whose "
             "MuJoCo replay on frictional ground also meets Eq. 10 (no slip over 0.5 mm, no lift-off before te; checked on "
             f"the range's 0.05 rad/s grid and edges). mu_s = {mu if mu is not None else doc.get('mu_s', 0.6)} unless an axis.", "",
             "| phi10 [deg] | paper's range | plan range (consistent) | at Td, te, s, phi_m | MuJoCo contact range | note |",
             "|---|---|---|---|---|---|"]
    for o in rows:
        r = o["phi10_deg"]
        if o["open"]:
            c = o["combo"]
            at = ", ".join(f"{c[k]:.3g}" for k in ("plan.Td", "plan.te", "plan.s", "plan.phi_m_deg") if k in c)
            extra = ", ".join(f"{k.split('.', 1)[1]} {v:.3g}" for k, v in c.items()
                              if k not in ("plan.Td", "plan.te", "plan.s", "plan.phi_m_deg"))
            mj = o.get("mujoco_range")
            mtxt = "not checked" if "mujoco_pass" not in o else (f"[{mj[0]:+.3f}, {mj[1]:+.3f}]" if mj else "none")
            note = extra
            if "mujoco_pass" in o and not all(o["mujoco_pass"]):
                note += (", " if note else "") + f"MuJoCo fails {sum(not v for v in o['mujoco_pass'])} of " \
                        f"{len(o['mujoco_pass'])} checked ({', '.join(sorted(set(o['mujoco_binding'])))})"
            lines.append(f"| {r:g} | {paper_text(r)} | [{o['range'][0]:+.3f}, {o['range'][1]:+.3f}] | {at} | {mtxt} | {note} |")
        else:
            why = f"closed: best margin {o['best_margin']:+.3f}, {o['binding']} binds at t = {o['binding_t']:.3f} s"
            if o.get("touchdown_ratio_min") is not None:
                why += (f"; whatever Td, te, s, phi_m: at touch-down |Ff|/Fn >= {o['touchdown_ratio_min']:.3f} for every "
                        "dphi10 of the space")
            opens = []
            if o.get("mu_s_needed") is not None:
                opens.append(f"mu_s >= {o['mu_s_needed']:.3f}")
            if o.get("nearest_open_phi10_deg") is not None:
                opens.append(f"phi10 = {o['nearest_open_phi10_deg']:g} deg")
            lines.append(f"| {r:g} | {paper_text(r)} | none | - | - | {why}; opens with {' or '.join(opens) or 'no change tried'} |")
    closed = [o for o in rows if not o["open"]]
    lines += ["", f"{len(rows) - len(closed)} of {len(rows)} rows admit stances; every paper row is listed with the paper's "
              "range beside it. For a closed row the mu_s that opens it is the smallest |Ff|/Fn peak among its evaluated "
              "stances that meet every other predicate (and realizable k), so no smaller mu_s opens it among those stances.",
              "",
              "Why rows close at touch-down whatever Td, te, s and phi_m: at t = 0 the forcing F0 sin(w t) is zero and the "
              "deflection starts from rest, so phi1''(0) and the whole state, hence Ff/Fn, depend only on phi10, dphi10 and "
              "Eq. 11's phi2(0), phi2'(0), phi2''(0) (and the opt-in touch-down state phi0, dphi0). A row is marked closed "
              "'whatever Td, te, s, phi_m' when that touch-down ratio exceeds mu_s for every dphi10 in the space's bounds "
              "(4001 values); only an opt-in axis that moves the t = 0 state (phi0, dphi0, Eq. 11's coefficients) or mu_s can "
              "open it."]
    return "\n".join(lines) + "\n"
