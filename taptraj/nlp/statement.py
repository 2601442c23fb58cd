"""What the tap-sequence NLP asks, stated on a transcription's expressions: the goal, the margins
and the objective (the problem's side; the transcription, :mod:`taptraj.nlp.transcription`, is the
method: rockit's ``ocp`` against its sampling methods).

:meth:`TapSequenceStatement.state` takes a built transcription (its Opti problem, its parameters
``p``, per tap the variables and the expressions ``pose0``, ``V2``, ``P``, ``rest``, and the final
pose) and adds the constraints below (each recorded in a named group per tap, for the shifted
multipliers of closed-loop warm starts), returning what a solution reports (:class:`Stated`).

Notation as in :mod:`taptraj.nlp.transcription` (k = 0 .. N-1 the tap index; world frame, SI):

* **Goal.** ``|q_N,xy - goal_xy|^2 <= tol_p^2`` and ``|theta_N - theta_goal| <= tol_h`` (no
  angle wrapping: headings are continuous; both shrunk by 1e-5 so that a final pose on the
  boundary passes :meth:`taptraj.problem.Tolerance.holds`). The objective is one of
  :class:`~taptraj.problem.NlpObjective`, in units of the tolerance.
* **Margins** (axisymmetric objects). Tap k's error ellipse at its rest pose has semi-axes
  ``c sigma_t D_k`` along its motion, ``c sigma_l D_k`` across it and ``c sigma_r A_k`` in
  heading (``c`` the confidence), sized from the largest tap k it must allow for: tap k as it
  is fired after the errors of the taps before it, re-aimed at its planned rest pose from
  wherever the object came to rest. With ``d_k``, ``alpha_k`` the planned tap's distance and
  rotation, ``D_0 = d_0``, ``A_0 = |alpha_0|`` and, propagated along the sequence (the worst
  point of the previous ellipse, per axis), ``D_k = d_k + c sigma_d D_{k-1}``,
  ``A_k = |alpha_k| + c sigma_r A_{k-1}`` (``sigma_d = sqrt(sigma_t^2 + sigma_l^2)``). Sized
  from the planned tap instead, each margin held for one error but not for the next: on the
  long task 7% of last re-aims at 2 sigma failed, 0.3% with the re-aimed tap (issue 18). Every
  robust margin keeps a clearance of :data:`CLEARANCE` (of the tolerance, of the next tap's
  cone slack, of the speed range) so that a re-solve after a real error starts inside its
  constraints, not on them. For a tap followed by
  another, the next tap's reachable-cone constraint ``|alpha'| <= S d'`` (S the cone's half-width,
  rad/m: the same constraint as the next impulse in its friction cone, for an axisymmetric
  object) and its speed range (``V^2`` scaling like the distance) are linearised in the pose
  error ``delta`` (the next tap re-aimed from where the object really is: ``d' = d - e'.delta``,
  ``alpha' = alpha - delta_theta``), and their worst case over the ellipse is ``slack - W`` with
  ``W = c sqrt((S sd_k)^2 + (sigma_r A_k)^2)``. The distance error ``sd_k`` is taken in its
  worst direction, ``sigma_d D_k``, not projected on the next tap's direction:
  the projection rewards taps at right angles to the previous one (its distance error then only
  turns the next tap, which an axisymmetric object does not mind), which makes the robust NLP
  nonconvex around the start-goal line where every warm start lies (measured in
  ``docs/benchmarks.md``, the NLP's formulation). For the last tap the whole
  ellipse must fit in the tolerance (``|miss| + c sigma_d D_N <= (1 - CLEARANCE) tol_p`` and
  likewise in heading). ``robust=True`` makes these constraints (then the friction cones of
  taps 1 .. N-1 are left out: the previous tap's margin holds each inside its cone with room to
  spare, and duplicate active constraints slow IPOPT); either way each tap's margin is
  reported. S is a parameter set per solve from the model's reachable cone
  (:func:`cone_half_width`; not a collocated slide at the friction cone's edge, which couples
  every margin to more variables). The margins' smooth ``|.|`` is ``sqrt(x^2 + e^2)`` with e 1e-4
  of the object's size (lengths) or 1e-3 of the heading tolerance (angles): IPOPT diverges with e
  near 0, and the exact alternatives (``|miss| <= tol - w`` squared, four linear heading
  constraints, ``h^2 >= W^2``) take more iterations (both measured in ``docs/benchmarks.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from taptraj.problem import NlpObjective

#: the friction cone and speed range are shrunk by this fraction (commands stay strictly inside)
INSET = 1e-5
#: a robust margin's clearance: the fraction of the tolerance (last tap), of the next tap's cone
#: slack ``S d'`` and of the speed range kept free beyond the worst case over the ellipse
CLEARANCE = 0.05


@dataclass(frozen=True)
class Stated:
    """What :meth:`TapSequenceStatement.state` added: ``miss`` (3,) final pose minus goal,
    ``steps`` per tap (distance, rotation), ``margins`` per tap (name -> expression, see
    :class:`~taptraj.nlp.result.TapMargin`), ``cone_slope`` the reachable cone's half-width
    parameter (None for an object that is not axisymmetric) and the ``objective``."""

    miss: object
    steps: list
    margins: list
    cone_slope: object
    objective: object


@dataclass(frozen=True)
class TapSequenceStatement:
    """The goal, margins and objective of an N-tap problem.

    ``objective`` what is minimised among the plans of one tap count; ``robust`` whether the
    margins are constraints (axisymmetric objects) or only reported.
    """

    objective: NlpObjective = NlpObjective.FEWEST_TAPS
    robust: bool = False

    def state(self, tx) -> Stated:
        """Add the goal and the margins to the transcription ``tx``'s problem; return them with the objective."""
        miss, steps, margins, cone_slope = self._goal_and_margins(tx)
        return Stated(miss, steps, margins, cone_slope, self._objective(tx, miss, steps))

    def _steps(self, tx):
        """Per tap: distance d_k (smooth) and rotation alpha_k (expressions)."""
        out = []
        for ex, v in zip(tx.expr, tx.vars):
            D = v.q_next - ex["pose0"]
            out.append((ca.sqrt(D[0] ** 2 + D[1] ** 2 + (1e-4 * tx.length_scale) ** 2), D[2]))
        return out

    def _reaimed(self, tx, steps, sig_d, sig_r, conf):
        """Per tap, ``(D_k, A_k)``: the distance and |rotation| of tap k re-aimed after the worst
        errors of the taps before it (module docstring; smooth ``|alpha|`` as the margins')."""
        tol_h = tx.p["tolerance"][1]
        out = []
        for k, (d, a) in enumerate(steps):
            abs_a = ca.sqrt(a**2 + (1e-3 * tol_h) ** 2)
            if k == 0:
                out.append((d, abs_a))
            else:
                D, A = out[-1]
                out.append((d + conf * sig_d * D, abs_a + conf * sig_r * A))
        return out

    def _goal_and_margins(self, tx) -> tuple:
        p = tx.p
        tol_p, tol_h = p["tolerance"][0], p["tolerance"][1]
        sig_t, sig_r, sig_l, conf = (p["errors"][i] for i in range(4))
        miss = tx.final - p["goal"]
        miss_p = ca.sqrt(miss[0] ** 2 + miss[1] ** 2 + (1e-3 * tol_p) ** 2)
        steps = self._steps(tx)
        sig_d = ca.sqrt(sig_t**2 + sig_l**2 + 1e-12)  # a tap's distance error per unit length, worst direction
        reaimed = self._reaimed(tx, steps, sig_d, sig_r, conf)
        DN, AN = reaimed[-1]
        # the last tap: its ellipse inside the tolerance (margins) or the nominal pose inside it
        wp = conf * sig_d * DN
        wh = conf * sig_r * AN
        margins: list[dict] = []
        # the reachable cone's half-width (rad/m), set per solve from the model's reachable cone
        cone_slope = None
        if tx.axisymmetric:
            cone_slope = tx.p["cone_slope"] = tx.opti.parameter()
        lo, hi = p["speed"][0], p["speed"][1]
        keep = 1 - CLEARANCE
        for k in range(tx.n_taps - 1):
            D, A = reaimed[k]
            d1, a1 = steps[k + 1]
            sd = ca.sqrt((sig_d * D) ** 2 + (1e-4 * tx.length_scale) ** 2)  # the next tap's distance error
            mk: dict = {"d_next": d1}
            if cone_slope is not None:
                W = conf * ca.sqrt((cone_slope * sd) ** 2 + (sig_r * A) ** 2 + (1e-3 * tol_h) ** 2)
                h_plus, h_minus = cone_slope * d1 - a1 - W, cone_slope * d1 + a1 - W
                mk.update(cone=ca.fmin(h_plus, h_minus), cone_ref=cone_slope * d1)
                if self.robust:  # (in units of the tolerance's heading; CLEARANCE of the slack S d' kept)
                    tx.constrain((k, "margin_cone+"), (keep * cone_slope * d1 - a1 - W) / tol_h >= 0)
                    tx.constrain((k, "margin_cone-"), (keep * cone_slope * d1 + a1 - W) / tol_h >= 0)
            V2 = tx.expr[k + 1]["V2"]
            wsp = conf * sd / d1
            mk.update(speed_up=1 - V2 * (1 + wsp) / hi**2, speed_down=V2 * (1 - wsp) - lo**2)
            if self.robust:
                tx.constrain((k, "margin_speed_max"), V2 * (1 + wsp) / hi**2 <= keep * (1 - INSET) ** 2)
                tx.constrain((k, "margin_speed_min"),
                             (keep * V2 * (1 - wsp) - (lo * (1 + INSET)) ** 2) / tx.speed_scale**2 >= 0)
            margins.append(mk)
        margins.append({"position": tol_p - ca.norm_2(miss[:2]) - wp, "heading": tol_h - ca.fabs(miss[2]) - wh})
        if self.robust:  # |miss| + w <= (1 - CLEARANCE) tol, |miss| smoothed (over-estimated) by 1e-3 tol
            tx.constrain((None, "goal_position"), (miss_p + wp) / tol_p <= keep)
            tx.constrain((None, "goal_heading+"), (miss[2] + wh) / tol_h <= keep)
            tx.constrain((None, "goal_heading-"), (-miss[2] + wh) / tol_h <= keep)
        else:  # (shrunk by INSET: a final pose on the boundary must still pass Tolerance.holds)
            tx.constrain((None, "goal_position"), (miss[0] ** 2 + miss[1] ** 2) / tol_p**2 <= (1 - INSET) ** 2)
            tx.constrain((None, "goal_heading"), tx.opti.bounded(-(1 - INSET), miss[2] / tol_h, 1 - INSET))
        return miss, steps, margins, cone_slope

    def _objective(self, tx, miss, steps):
        p = tx.p
        tol_p, tol_h = p["tolerance"][0], p["tolerance"][1]
        sig_t, sig_r, sig_l = p["errors"][0], p["errors"][1], p["errors"][2]
        nominal = (miss[0] ** 2 + miss[1] ** 2) / tol_p**2 + miss[2] ** 2 / tol_h**2
        scale = tx.impulse_scale()
        reg = 1e-3 * sum(ca.sumsqr(v.P) / scale**2 for v in tx.vars)
        if self.objective is NlpObjective.TOTAL_IMPULSE:
            return sum(ca.sqrt(ca.sumsqr(v.P) + (1e-9 * scale) ** 2) / scale for v in tx.vars)
        rho = tx.slider.rho
        excursion = sum((v.q_next[0] - ex["pose0"][0]) ** 2 + (v.q_next[1] - ex["pose0"][1]) ** 2
                        + (rho * (v.q_next[2] - ex["pose0"][2])) ** 2 for v, ex in zip(tx.vars, tx.expr))
        if self.objective is NlpObjective.EXCURSION:
            return excursion / tx.length_scale**2
        if self.objective is NlpObjective.FINAL_ERROR:
            dN, aN = steps[-1]
            return nominal + (sig_t**2 + sig_l**2) * dN**2 / tol_p**2 + (sig_r * aN) ** 2 / tol_h**2
        # fewest taps: within one N, the shortest excursion (regularised) that aims at the goal
        return excursion / tx.length_scale**2 + nominal + reg

