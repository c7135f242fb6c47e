"""The stance phase: Eq. 9's deflection, the planner (Eq. 7-11), RK45 over many points, grids, Eq. 10 and its margins, plan.csv."""
