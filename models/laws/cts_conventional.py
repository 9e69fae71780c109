"""Conventional cooperative-task-space law (Table 2.5 row 2, §2.4.3.1): KDL-style Jacobians.

``J = [J_abs^KDL (2.34); J_rel^KDL (2.35)]``, ``ξ = [ξ_KDL,abs; R_r ξ_KDL,rel]``
(2.36)–(2.37), the relative error rotated to the base frame (E11)
(:func:`~screwdq.symbolic.kinematic_control.cts_conventional_command`).
Gains: Table 2.5, λ_abs = 300 / 300, λ_rel = 500 (orientation) / 100 (position).
"""
from __future__ import annotations

from screwdq.symbolic.kinematic_control import CTSGains, cts_conventional_command

from . import CTS, Law, register

register(Law("conventional", CTS, CTSGains(300.0, 300.0, 500.0, 100.0), cts_conventional_command,
             "conventional CTS step: (2.34), (2.35), law (2.36), E11 frame change",
             ("(2.34)", "(2.35)", "(2.36)", "(2.37)", "E11")))
