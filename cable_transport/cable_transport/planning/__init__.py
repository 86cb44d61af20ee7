"""Paper 2's formation planner (Lippi & Marino 2018, Sec. III-IV): the object trajectory, the
formation parametrisation (34), the feasible-wrench zonotope (15) and its volume, the load
allocation QP (33) behind the stage cost l(k) of (29)-(30), and dynamic programming (31)-(32).

Entry point: :func:`cable_transport.planning.planner.plan` on a
:class:`cable_transport.planning.problem.PlanProblem`.
"""
