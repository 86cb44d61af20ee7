"""Paper 2 (Lippi & Marino, ICRA 2018): UAVs on cables and ground manipulators carrying one object.

``team``: the validated team description (Sec. II, Sec. IV); ``model``: the constrained model
(1)-(28) with the Udwadia-Kalaba constraint wrenches; ``simulate``: a forward simulation of that
model. The planner of Sec. III lives in :mod:`cable_transport.planning`.
"""
