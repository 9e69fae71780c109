"""DQ cooperative-task-space law (Table 2.5 row 1): screw errors (A.73) on the DQ Jacobians.

``J = [J_abs; J_rel (2.20)]``, ``ξ = [λ 2 ln(x_abs,d x_abs*); λ 2 ln(x_rel,d x_rel*)]``
(:func:`~screwdq.symbolic.kinematic_control.cts_dq_command`).  ``dq`` uses the
exact absolute Jacobian (E6) and is the default controller; ``dq_as_printed``
uses (2.33) as printed (mean angular velocity).  The two agree while the tips
turn relative to each other about the current relative axis, as in the
thesis' two tasks.  Gains: Table 2.5's λ = 250 for all four.
"""
from __future__ import annotations

from functools import partial

from screwdq.symbolic.kinematic_control import CTSGains, cts_dq_command

from . import CTS, Law, register

TABLE_2_5 = CTSGains(250.0, 250.0, 250.0, 250.0)

register(Law("dq", CTS, TABLE_2_5, cts_dq_command,
             "whole DQ CTS control step: exact absolute Jacobian (E6), (2.20), screw law (A.73)",
             ("(2.20)", "(2.23)-(2.27)", "(A.73)", "E6")))
register(Law("dq_as_printed", CTS, TABLE_2_5, partial(cts_dq_command, as_printed=True),
             "whole DQ CTS control step as printed: (2.33), (2.20), screw law (A.73)",
             ("(2.33)", "(2.20)", "(A.73)")))
