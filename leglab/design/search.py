"""The design search: stances of the Table I leg that meet Eq. 10 with margin (analytic only).

1. A scrambled Sobol sample (``scipy.stats.qmc.Sobol``) of the space maps the region: every
   point planned by :func:`leglab.stance.margins.plan_many` and scored by its Eq. 10 margins.
2. ``scipy.optimize.differential_evolution`` (``vectorized=True``, deferred updating; its first
   population the best Sobol points) optimises the objective over the same batched planner.
3. ``scipy.optimize.minimize`` (bounded Nelder-Mead) refines the best point.

Objectives (minimised internally): ``margin`` (maximise the smallest margin), ``peak_torque``
(max |tau1|, |tau2| [N m]), ``stiffness_range`` (how far k(t) leaves Sec. 4.3's VSA range,
relative to its width; ties broken by margin) and ``motor_work`` (the motors' absolute work
[J]); the last three subject to margin > 0 (any feasible stance ranks before any infeasible one).
Evaluation runs through a ``runner(fn, jobs) -> results`` (in this process by default; the
validate command passes its executors). Reproducible with ``seed``: the chunks, hence the
stacked solves, depend only on the points, never on how many workers run them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from scipy.optimize import differential_evolution, minimize

from leglab.design.space import Space, base_value
from leglab.errors import ConfigError, PlanError
from leglab.model.params import Params, default_params
from leglab.stance import margins as mg

OBJECTIVES = ("margin", "peak_torque", "stiffness_range", "motor_work")
METRICS = tuple(f"margin_{n}" for n in mg.PREDICATES) + (
    "margin", "binding", "binding_t", "k_min", "k_max", "peak_torque", "motor_work", "stiffness_excess")
INFEASIBLE_OFFSET = 1e6  # non-margin objectives: an infeasible stance scores above every feasible one


@dataclass
class Budget:
    """How much the search evaluates (defaults: at least 100,000 candidate stances)."""

    sobol_log2: int = 16  # 2^16 = 65,536 Sobol points
    de_popsize: int = 64  # population = popsize x dimensions
    de_maxiter: int = 100
    local_maxfev: int = 300
    n_t: int = 101  # samples per stance in the search (the best is re-planned at plan.n_samples)
    chunk: int = 512  # stances per stacked solve (fixed: results do not depend on the workers)
    rtol: float = 1e-9
    atol: float = 1e-11

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class EvalJob:
    """A chunk of points to plan and score (picklable: plain data)."""

    params: dict[str, Any]
    keys: list[str]
    fixed: dict[str, float]
    x: np.ndarray  # (G, D)
    n_t: int
    rtol: float
    atol: float


def _space_of(job: EvalJob) -> tuple[Params, Callable[[str], Any]]:
    p = default_params().replace(**job.params)
    cols = {k: job.x[:, i] for i, k in enumerate(job.keys)}

    def value(key: str):
        if key in cols:
            return cols[key]
        if key in job.fixed:
            return np.full(job.x.shape[0], job.fixed[key])
        return np.full(job.x.shape[0], base_value(p, key))

    return p, value


def stance_values(p: Params, value: Callable[[str], Any]) -> tuple[dict[str, Any], np.ndarray, np.ndarray]:
    """Per-stance planner values (SI), mu_s and the k scale (l30_base / l30)^2."""
    coeffs = np.stack([value(f"plan.phi2_coeffs_deg[{i}]") for i in range(len(p.plan.phi2_coeffs_deg))])
    vals = {"phi10": np.deg2rad(value("plan.phi10_deg")), "dphi10": value("plan.dphi10"), "Td": value("plan.Td"),
            "te": value("plan.te"), "s": value("plan.s"), "phi_m": np.deg2rad(value("plan.phi_m_deg")),
            "phi0": np.deg2rad(value("plan.phi0_deg")), "dphi0": value("plan.dphi0"), "coeffs_deg": coeffs}
    k_scale = (p.spring.l30 / value("spring.l30")) ** 2  # torsional law: k l30^2 is what the plan fixes
    return vals, value("plan.mu_s"), k_scale


def _failed(n: int) -> dict[str, np.ndarray]:
    out = {k: np.full(n, np.nan) for k in METRICS if k != "binding"}
    out.update({f"margin_{p}": np.full(n, mg.MARGIN_FLOOR) for p in mg.PREDICATES})
    out["margin"] = np.full(n, mg.MARGIN_FLOOR)
    out["binding"] = np.full(n, "plan failed", dtype="<U16")
    return out


def _score(p: Params, vals, mu, ks, idx: np.ndarray, n_t, rtol, atol) -> dict[str, np.ndarray]:
    sub = {k: (v[:, idx] if k == "coeffs_deg" else v[idx]) for k, v in vals.items()}
    try:
        st = mg.plan_many(p, sub, n_t, rtol, atol)
        m = mg.stance_metrics(p, st, mu[idx], ks[idx])
        m["binding"] = m["binding"].astype("<U16")
        return {k: m[k] for k in METRICS}
    except PlanError:
        if idx.size == 1:
            return _failed(1)
        h = idx.size // 2
        a, b = _score(p, vals, mu, ks, idx[:h], n_t, rtol, atol), _score(p, vals, mu, ks, idx[h:], n_t, rtol, atol)
        return {k: np.concatenate([a[k], b[k]]) for k in METRICS}


def evaluate_job(job: EvalJob) -> dict[str, np.ndarray]:
    """Plan and score one chunk: every metric per point (a failing plan scores MARGIN_FLOOR)."""
    p, value = _space_of(job)
    vals, mu, ks = stance_values(p, value)
    return _score(p, vals, np.asarray(mu, float), np.asarray(ks, float), np.arange(job.x.shape[0]),
                  job.n_t, job.rtol, job.atol)


Runner = Callable[[Callable[[Any], Any], Sequence[Any]], list]


def in_process(fn: Callable[[Any], Any], jobs: Sequence[Any]) -> list:
    return [fn(j) for j in jobs]


def objective_values(metrics: dict[str, np.ndarray], objective: str) -> np.ndarray:
    """What the search minimises, per point (see module docstring)."""
    margin = metrics["margin"]
    if objective == "margin":
        return -margin
    q = {"peak_torque": metrics["peak_torque"], "motor_work": metrics["motor_work"],
         "stiffness_range": metrics["stiffness_excess"] - 1e-3 * margin}[objective]
    q = np.nan_to_num(q, nan=INFEASIBLE_OFFSET)
    return np.where(margin > 0, q, INFEASIBLE_OFFSET - margin)


@dataclass
class Evaluator:
    """Evaluates points (G, D) through a runner, and records every evaluated point."""

    space: Space
    budget: Budget
    runner: Runner = in_process
    x: list[np.ndarray] = field(default_factory=list)
    stage: list[np.ndarray] = field(default_factory=list)
    metrics: list[dict[str, np.ndarray]] = field(default_factory=list)
    seconds: float = 0.0

    def __call__(self, x: np.ndarray, stage: str) -> dict[str, np.ndarray]:
        t0 = time.perf_counter()
        x = np.atleast_2d(np.asarray(x, float))
        params = self.space.base.to_dict()
        for key in self.space.base.derived:
            sec, name = key.split(".")
            params[sec].pop(name)
        c = self.budget.chunk
        jobs = [EvalJob(params, self.space.keys, dict(self.space.fixed), x[i:i + c], self.budget.n_t,
                        self.budget.rtol, self.budget.atol) for i in range(0, x.shape[0], c)]
        parts = self.runner(evaluate_job, jobs)
        out = {k: np.concatenate([r[k] for r in parts]) for k in METRICS}
        self.x.append(x)
        self.stage.append(np.full(x.shape[0], stage))
        self.metrics.append(out)
        self.seconds += time.perf_counter() - t0
        return out

    def table(self) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        return (np.concatenate(self.x), np.concatenate(self.stage),
                {k: np.concatenate([m[k] for m in self.metrics]) for k in METRICS})


@dataclass
class SearchResult:
    space: Space
    objective: str
    seed: int
    budget: Budget
    x: np.ndarray  # (P, D) every evaluated point
    stage: np.ndarray  # (P,) sobol / de / local / map
    metrics: dict[str, np.ndarray]
    best_x: np.ndarray  # (D,)
    best_index: int
    timings: dict[str, float]
    n_search: int  # points evaluated by the search itself (not the maps)
    de_message: str = ""

    @property
    def feasible(self) -> np.ndarray:
        return self.metrics["margin"] > 0

    def searched(self) -> np.ndarray:
        return np.isin(self.stage, ("sobol", "de", "local"))

    def region_bounds(self) -> dict[str, list[float] | None]:
        ok = self.feasible & self.searched()
        return {k: ([float(self.x[ok, i].min()), float(self.x[ok, i].max())] if ok.any() else None)
                for i, k in enumerate(self.space.keys)}

    def binding_counts(self) -> dict[str, int]:
        b = self.metrics["binding"][self.searched() & ~self.feasible]
        names, counts = np.unique(b, return_counts=True)
        return {str(n): int(c) for n, c in sorted(zip(names, counts), key=lambda nc: -nc[1])}

    def ranked(self, n: int, min_dist: float = 0.02) -> list[int]:
        """Indices of the n best distinct points (unit-cube distance >= min_dist between them)."""
        f = objective_values(self.metrics, self.objective)
        lo, hi = np.array(self.space.bounds).T
        u = (self.x - lo) / (hi - lo)
        picked: list[int] = []
        for i in np.argsort(f, kind="stable"):
            if not self.searched()[i]:
                continue
            if all(np.linalg.norm(u[i] - u[j]) >= min_dist for j in picked):
                picked.append(int(i))
            if len(picked) == n:
                break
        return picked

    def boundary(self, n: int, seed: int, min_dist: float = 0.05) -> list[int]:
        """n points spread along margin = 0 (the smallest |margin| of the searched points)."""
        ok = self.searched() & np.isfinite(self.metrics["margin"]) & (self.metrics["binding"] != "plan failed")
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return []
        lo, hi = np.array(self.space.bounds).T
        u = (self.x - lo) / (hi - lo)
        order = idx[np.argsort(np.abs(self.metrics["margin"][idx]), kind="stable")][: max(50 * n, 1000)]
        rng = np.random.default_rng(seed)
        order = order[rng.permutation(order.size)]
        picked: list[int] = []
        for i in order:  # spread: a feasible and an infeasible side, far from each other
            if all(np.linalg.norm(u[i] - u[j]) >= min_dist for j in picked):
                picked.append(int(i))
            if len(picked) == n:
                break
        return picked


def search(space: Space, objective: str = "margin", seed: int = 0, budget: Budget | None = None,
           runner: Runner = in_process, progress: Callable[[str], None] | None = None) -> SearchResult:
    """Sobol map, differential evolution, local refinement (see the module docstring)."""
    if objective not in OBJECTIVES:
        raise ConfigError(f"--objective {objective!r}: unknown; allowed: {', '.join(OBJECTIVES)}")
    budget = budget or Budget()
    say = progress or (lambda s: None)
    ev = Evaluator(space, budget, runner)
    lo, hi = np.array(space.bounds).T
    d = len(space.axes)
    timings: dict[str, float] = {}

    from scipy.stats import qmc  # lazily: scipy.stats costs ~1 s at import, and only the search needs it

    t0 = time.perf_counter()
    sob = qmc.scale(qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(budget.sobol_log2), lo, hi)
    say(f"Sobol map: {sob.shape[0]} stances")
    m = ev(sob, "sobol")
    timings["sobol_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    f = objective_values(m, objective)
    npop = budget.de_popsize * d
    init = sob[np.argsort(f, kind="stable")[:npop]]
    say(f"differential evolution: population {npop}, up to {budget.de_maxiter} generations")
    de = differential_evolution(lambda xt: objective_values(ev(xt.T, "de"), objective), list(zip(lo, hi)),
                                vectorized=True, updating="deferred", seed=seed, init=init,
                                maxiter=budget.de_maxiter, polish=False, tol=0.0, atol=0.0)
    timings["de_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    say("local refinement (Nelder-Mead)")
    loc = minimize(lambda x: float(objective_values(ev(x[None], "local"), objective)[0]), de.x, method="Nelder-Mead",
                   bounds=list(zip(lo, hi)), options={"maxfev": budget.local_maxfev, "xatol": 1e-6, "fatol": 1e-9})
    timings["local_s"] = time.perf_counter() - t0

    x, stage, metrics = ev.table()
    fall = objective_values(metrics, objective)
    best = int(np.argmin(fall))
    timings["evaluate_s"] = ev.seconds
    timings["search_s"] = timings["sobol_s"] + timings["de_s"] + timings["local_s"]
    return SearchResult(space=space, objective=objective, seed=seed, budget=budget, x=x, stage=stage, metrics=metrics,
                        best_x=x[best], best_index=best, timings=timings, n_search=int(x.shape[0]),
                        de_message=f"{de.message} ({de.nit} generations); local: {loc.message}")


def slice_points(result: SearchResult, ax: tuple[int, int], n: int = 41) -> np.ndarray:
    """(n*n, D) points of a 2-D slice through the best stance along axes ``ax``."""
    lo, hi = np.array(result.space.bounds).T
    g0, g1 = np.linspace(lo[ax[0]], hi[ax[0]], n), np.linspace(lo[ax[1]], hi[ax[1]], n)
    a, b = np.meshgrid(g0, g1, indexing="xy")
    x = np.repeat(result.best_x[None], a.size, axis=0)
    x[:, ax[0]], x[:, ax[1]] = a.ravel(), b.ravel()
    return x
