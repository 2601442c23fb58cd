"""Loggers: taptraj's results written into a Rerun recording, on the schema of :mod:`taptraj.viz.schema`.

Frames and units as in :mod:`taptraj.model.shapes`: world frame x, y on the table (m), angles
rad CCW, poses are footprint-centre poses ``(x, y, theta)``. Configuration-space points are
``(x, theta)`` (m, rad), where x is the distance along a world line, the *cspace axis* (by
default the world x axis; :meth:`Logger.set_cspace_axis` chooses another, e.g. the direction of
a cone). Every spatial entity lies in the plane z = 0.

Timing. A :class:`Logger` keeps a clock (s) and a current tap index. A slide logged without an
explicit start begins at the clock, and the clock moves to its stop time, so consecutive taps
lie end to end on the ``time`` timeline. Taps, cones, sets, goals and results logged without an
explicit time are stamped with the current tap index and the clock.

Taps and cones take plain numbers and arrays, so any model (the impact model, a planner, a
measurement) can log them without this layer knowing its classes.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import rerun as rr

from taptraj.viz import schema
from taptraj.viz.blueprint import Contents

OBJECT_COLOR = (80, 170, 255)
REST_COLOR = (150, 150, 150)
GOAL_COLOR = (80, 220, 120)
PATH_COLOR = (255, 200, 60)
DEVICE_COLOR = (220, 90, 220)
CONTACT_COLOR = (255, 255, 255)
IMPULSE_COLOR = (255, 80, 60)
NORMAL_COLOR = (180, 180, 180)
CONE_COLOR = (120, 200, 255)
SET_COLOR = (200, 160, 255)
V_COLOR = (255, 160, 40)
OMEGA_COLOR = (80, 200, 255)
PLAN_COLOR = (120, 255, 200)
#: a diagnosed trial's paths and profiles: measured, and the two models' predictions
DIAGNOSIS_COLORS = {"measured": (240, 240, 240), "nominal": (80, 170, 255), "fitted": (255, 90, 70)}
#: an experiment's planner variants, in the order they are first logged
VARIANT_COLORS = ((255, 170, 50), (90, 200, 255), (120, 230, 120), (240, 110, 200), (250, 240, 110),
                  (180, 140, 255), (255, 110, 90), (120, 240, 220))

#: rate (Hz) at which slides are sampled unless told
DEFAULT_RATE_HZ = 100.0
#: a logged slide has at most this many samples (a slow slide of hours would otherwise log millions)
MAX_SLIDE_SAMPLES = 20_000
#: display length (m) of devices and arrows before an object has been logged
DEFAULT_LENGTH = 0.05
_LINE = rr.Radius.ui_points(1.5)
_THIN = rr.Radius.ui_points(1.0)
_DOT = rr.Radius.ui_points(4.0)


class Logger:
    """Writes slides, taps, cones and results into one Rerun recording stream.

    Parameters
    ----------
    stream : rerun.RecordingStream
        Where to log (a stream object, never the global recording).
    rate_hz : float
        Rate (Hz) at which slides are sampled for the ``time`` timeline.
    impulse_scale : float, optional
        Drawing scale of impulse arrows (m per N s). Default: the first tap's arrow is one
        object size long, and later taps keep that scale.

    Examples
    --------
    >>> import rerun as rr
    >>> from taptraj.config import slider_from_blocks
    >>> from taptraj.model.sliding import slide
    >>> s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    >>> log = Logger(rr.RecordingStream("taptraj"))
    >>> traj = log.log_slide(slide(s, [0.5, 0.0], 2.0), tap=0)
    >>> log.clock == float(traj.t[-1])  # the next slide starts where this one stopped
    True
    """

    def __init__(
        self, stream: rr.RecordingStream, rate_hz: float = DEFAULT_RATE_HZ, impulse_scale: float | None = None
    ):
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0 (got {rate_hz})")
        self.stream = stream
        self.rate_hz = float(rate_hz)
        self.impulse_scale = impulse_scale
        self.clock = 0.0
        self.tap = 0
        #: what was logged, for the layout (``world`` and ``cspace`` are its extents)
        self.contents = Contents()
        self.world = self.contents.world
        self.cspace = self.contents.cspace
        self._ipopt: dict[str, list[np.ndarray]] = {}
        self._residuals: dict[str, dict[str, list[float]]] = {}
        self._body = None
        self._outline = None
        self.cspace_scale = 1.0  # m/rad: theta is drawn as cspace_scale * theta
        self._axis_origin, self._axis_direction = np.zeros(2), np.array([1.0, 0.0])
        self._log_frames()

    # ------------------------------------------------------------------ static geometry
    def _log_frames(self) -> None:
        """Static, once per stream: the planes' axes (z up), the cspace marker, the series styles."""
        self.stream.log(schema.ROOT, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.stream.log(
            schema.CSPACE_OBJECT_MARKER,
            rr.Points3D([[0, 0, 0]], colors=OBJECT_COLOR, radii=_DOT),
            static=True,
        )
        self.stream.log(schema.SERIES_V, rr.SeriesLines(names="|v| (m/s)", colors=V_COLOR), static=True)
        self.stream.log(
            schema.SERIES_OMEGA, rr.SeriesLines(names="omega (rad/s)", colors=OMEGA_COLOR), static=True
        )

    def log_object(self, body) -> None:
        """Log the object's static geometry (outline with a heading tick, centre of mass) once.

        Parameters
        ----------
        body : taptraj.model.shapes.Body
            The slider's body; a second call with the same body does nothing, with another
            body it is an error (one object per recording).
        """
        if self._body is body:
            return
        if self._body is not None:
            raise ValueError("this recording already holds another object (one object per recording)")
        fp = body.footprint
        outline = np.asarray(fp.outline(), dtype=float)
        # the outline closed, and a tick from the centre along body x so rotation shows on a disk
        strips = [np.vstack([outline, outline[:1]]), np.array([[0.0, 0.0], [0.5 * fp.size, 0.0]])]
        self._body, self._outline = body, strips
        # configuration space is drawn with theta scaled by the gyration radius: both axes in m
        self.cspace_scale = self.contents.cspace_scale = body.gyration_radius
        self.stream.log(schema.CSPACE, rr.Transform3D(scale=[1.0, self.cspace_scale, 1.0]), static=True)
        self.stream.log(
            schema.OBJECT_OUTLINE,
            rr.LineStrips3D([_z0(s) for s in strips], colors=OBJECT_COLOR, radii=_LINE),
            static=True,
        )
        self.stream.log(
            schema.OBJECT_COM,
            rr.Points3D([_z0(body.com)], colors=OBJECT_COLOR, radii=_DOT, labels=["COM"], show_labels=False),
            static=True,
        )

    # ------------------------------------------------------------------ slides
    def log_slide(
        self, slide, tap: int | None = None, t_start: float | None = None, rate_hz: float | None = None
    ):
        """Log a slide to rest: object pose and configuration over time, v(t), omega(t), paths.

        Parameters
        ----------
        slide : taptraj.model.sliding.Slide
            The slide; its body is logged first if it was not yet.
        tap : int, optional
            Tap index (``tap`` timeline); default the current one.
        t_start : float, optional
            Time (s, ``time`` timeline) at which the slide starts; default the clock.
        rate_hz : float, optional
            Sampling rate (Hz); default the logger's. A long slide is sampled more sparsely, so
            that it never takes more than :data:`MAX_SLIDE_SAMPLES` samples.

        Returns
        -------
        taptraj.model.sliding.Trajectory
            The samples that were logged (times relative to the slide's start).
        """
        self.log_object(slide.slider.body)
        rate = rate_hz or self.rate_hz
        if slide.stop_time * rate > MAX_SLIDE_SAMPLES:
            rate = MAX_SLIDE_SAMPLES / slide.stop_time
        traj = slide.sample(rate_hz=rate)
        k = self._set_tap(tap)
        t0 = self.clock if t_start is None else float(t_start)
        n = len(traj.t)
        index = [
            rr.TimeColumn(schema.TAP, sequence=np.full(n, k)),
            rr.TimeColumn(schema.TIME, duration=t0 + traj.t),
        ]
        x, y, theta = traj.pose.T
        cx = self._along(traj.pose[:, :2])
        zero = np.zeros(n)
        half = theta / 2
        self.stream.send_columns(
            schema.OBJECT,
            indexes=index,
            columns=rr.Transform3D.columns(
                translation=np.column_stack([x, y, zero]),
                quaternion=np.column_stack([zero, zero, np.sin(half), np.cos(half)]),  # xyzw, about z
            ),
        )
        self.stream.send_columns(
            schema.CSPACE_OBJECT,
            indexes=index,
            columns=rr.Transform3D.columns(translation=np.column_stack([cx, theta, zero])),
        )
        self.stream.send_columns(
            schema.SERIES_V, indexes=index, columns=rr.Scalars.columns(scalars=traj.speed)
        )
        self.stream.send_columns(
            schema.SERIES_OMEGA, indexes=index, columns=rr.Scalars.columns(scalars=traj.twist[:, 2])
        )

        # the whole path when the slide starts, the resting outline when it stops
        self._at(k, t0)
        self.stream.log(
            schema.tap_part(k, "path"),
            rr.LineStrips3D([np.column_stack([x, y, zero])], colors=PATH_COLOR, radii=_THIN),
        )
        self.stream.log(
            schema.cspace_tap_path(k),
            rr.LineStrips3D([np.column_stack([cx, theta, zero])], colors=PATH_COLOR, radii=_THIN),
        )
        self._at(k, t0 + slide.stop_time)
        self.stream.log(
            schema.tap_part(k, "rest"),
            rr.LineStrips3D(
                [_z0(s) for s in self._placed(slide.final_pose)],
                colors=REST_COLOR,
                radii=_THIN,
                labels=[f"rest {k}"],
                show_labels=False,
            ),
        )

        size = slide.slider.body.footprint.size
        self.world.include(traj.pose[:, :2], pad=size)
        self.contents.slides += 1
        self.cspace.include(np.column_stack([cx, theta]))
        self.clock = t0 + slide.stop_time
        return traj

    # ------------------------------------------------------------------ taps
    def log_tap(
        self,
        tap: int,
        device_pose,
        contact_point,
        impulse,
        speed: float,
        slide=None,
        *,
        t: float | None = None,
        normal=None,
        mu_contact: float | None = None,
    ) -> None:
        """Log one tap: tapping device, contact point, impulse; and the slide it starts.

        Parameters
        ----------
        tap : int
            Tap index k (``tap`` timeline); entities go under ``world/taps/{k}/``.
        device_pose : array_like, shape (3,)
            Device pose, world frame: where the striker starts, its tip or face centre ``(x, y)``
            (m), and its heading (rad), the direction it travels (as in
            :mod:`taptraj.model.device`: a standoff behind the contact).
        contact_point : array_like, shape (2,)
            Contact point on the object's boundary, world frame, m.
        impulse : array_like, shape (2,)
            Impulse applied to the object, world frame, N s.
        speed : float
            Striker speed at impact, m/s.
        slide : taptraj.model.sliding.Slide, optional
            The slide the tap starts; logged from the tap's time on.
        t : float, optional
            Time of the tap (s); default the clock (the rest time of the previous slide).
        normal : array_like, shape (2,), optional
            Inward unit contact normal (into the object), world frame.
        mu_contact : float, optional
            Striker-object friction coefficient; with ``normal`` draws the friction cone.
        """
        if slide is not None:
            self.log_object(slide.slider.body)
        k = self._set_tap(tap)
        t = self.clock if t is None else float(t)
        pose = _vec(device_pose, 3, "device_pose")
        contact = _vec(contact_point, 2, "contact_point")
        p = _vec(impulse, 2, "impulse")
        length = self._display_length()
        self._at(k, t)

        heading = np.array([np.cos(pose[2]), np.sin(pose[2])])
        centre = pose[:2] - heading * length / 2  # the device's front face at the striker's start
        self.stream.log(
            schema.tap_part(k, "device"),
            rr.Boxes3D(
                centers=[_z0(centre)],
                half_sizes=[[length / 2, length / 8, length / 16]],
                rotation_axis_angles=[rr.RotationAxisAngle(axis=[0, 0, 1], radians=pose[2])],
                colors=DEVICE_COLOR,
                radii=_THIN,
                labels=[f"tap {k}"],
            ),
            rr.AnyValues(striker_speed=float(speed), heading=float(pose[2])),
        )
        self.stream.log(
            schema.tap_part(k, "contact"), rr.Points3D([_z0(contact)], colors=CONTACT_COLOR, radii=_DOT)
        )
        magnitude = float(np.hypot(*p))
        if self.impulse_scale is None and magnitude > 0:
            self.impulse_scale = length / magnitude
        scale = self.impulse_scale or 0.0
        self.stream.log(
            schema.tap_part(k, "impulse"),
            rr.Arrows3D(
                origins=[_z0(contact)],
                vectors=[_z0(p * scale)],
                colors=IMPULSE_COLOR,
                radii=_LINE,
                labels=[f"P = {magnitude:.3g} N s"],
                show_labels=False,
            ),
            rr.AnyValues(impulse=p.tolist(), impulse_scale=scale),
        )
        self.world.include(
            np.vstack([pose[:2], centre - heading * length / 2, contact, contact + p * scale]), pad=length / 4
        )
        if normal is not None:
            n = _vec(normal, 2, "normal")
            n = n / np.hypot(*n)
            self.stream.log(
                schema.tap_part(k, "normal"),
                rr.Arrows3D(
                    origins=[_z0(contact)], vectors=[_z0(0.6 * length * n)], colors=NORMAL_COLOR, radii=_THIN
                ),
            )
            if mu_contact is not None:
                half = np.arctan(mu_contact)
                edges = [np.array([contact, contact + 0.6 * length * _rotate(n, s * half)]) for s in (-1, 1)]
                self.stream.log(
                    schema.tap_part(k, "friction_cone"),
                    rr.LineStrips3D([_z0(e) for e in edges], colors=NORMAL_COLOR, radii=_THIN),
                )
        elif mu_contact is not None:
            raise ValueError("mu_contact needs the contact normal")
        if slide is not None:
            self.log_slide(slide, tap=k, t_start=t)

    # ------------------------------------------------------------------ configuration space
    def set_cspace_axis(self, direction: float = 0.0, origin=(0.0, 0.0)) -> None:
        """Choose the world line whose distance is the configuration plane's x.

        Parameters
        ----------
        direction : float
            World direction of the line, rad (0: the world x axis).
        origin : array_like, shape (2,)
            World point (m) where x = 0.

        Set it before logging the slides and goals it should apply to (e.g. to the direction of
        the cones of a ``cone`` command); cones and sets are given in (x, theta) already.
        """
        self._axis_origin = _vec(origin, 2, "origin")
        self._axis_direction = np.array([np.cos(direction), np.sin(direction)])

    def _along(self, points) -> np.ndarray:
        """Configuration-plane x (m) of world points (..., 2): distance along the cspace axis."""
        return (np.asarray(points, dtype=float).reshape(-1, 2) - self._axis_origin) @ self._axis_direction

    def log_cone(
        self, name: str, apex, slopes, extent: float, *, tap: int | None = None, t: float | None = None
    ) -> None:
        """Log a reachable displacement cone in configuration space at ``cspace/cones/{name}``.

        Parameters
        ----------
        name : str
            Path segment naming the cone (letters, digits, ``_.+-``).
        apex : array_like, shape (2,)
            Apex configuration ``(x, theta)``, m and rad.
        slopes : array_like, shape (2,)
            Smallest and largest displacement ratio dtheta/dx of the cone's rays, rad/m.
        extent : float
            Signed x-length (m) of the drawn rays: > 0 opens towards +x (a reachable cone),
            < 0 towards -x (a backprojection placed at a goal).
        """
        a = _vec(apex, 2, "apex")
        lo, hi = sorted(_vec(slopes, 2, "slopes"))
        if not np.isfinite(extent) or extent == 0:
            raise ValueError(f"extent must be a finite non-zero length (got {extent})")
        corners = [a, a + extent * np.array([1.0, lo]), a + extent * np.array([1.0, hi])]
        self._polygon(
            schema.cone(name),
            corners,
            GOAL_COLOR if name.startswith("goal") else CONE_COLOR,
            name,
            tap,
            t,
            rr.AnyValues(apex=a.tolist(), slopes=[lo, hi], extent=float(extent)),
        )

    def log_cspace_set(self, name: str, vertices, *, tap: int | None = None, t: float | None = None) -> None:
        """Log a set of configurations, a closed polygon ``(k, 2)`` in (x, theta), at ``cspace/sets/{name}``.

        Vertices are (m, rad); use it for intersections, subgoal regions, error ellipses.
        """
        v = np.asarray(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError("vertices: need at least 3 finite (x, theta) rows")
        self._polygon(schema.cspace_set(name), list(v), GOAL_COLOR if name == "tolerance" else SET_COLOR, name, tap, t)

    def _polygon(self, path, corners, color, label, tap, t, *extra) -> None:
        self._at(self._set_tap(tap), t)
        ring = np.vstack([*corners, corners[0]])
        self.stream.log(path, rr.LineStrips3D([_z0(ring)], colors=color, radii=_LINE, labels=[label], show_labels=False),
                        *extra)
        self.cspace.include(ring)

    # ------------------------------------------------------------------ plans
    def log_plan_path(self, plan: str, poses, *, tap: int | None = None, t: float | None = None) -> None:
        """Log a planned path: footprint-centre poses (k, 3) joined, on the table and in (x, theta).

        Logged at ``world/plan/{plan}/path`` and ``cspace/plan/{plan}/path``; a later call replaces it.
        """
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        if len(p) < 2 or not np.all(np.isfinite(p)):
            raise ValueError("poses: need at least 2 finite (x, y, theta) rows")
        self._at(self._set_tap(tap), t)
        self.stream.log(schema.plan_path(plan), rr.LineStrips3D([_z0(p[:, :2])], colors=PLAN_COLOR, radii=_LINE,
                                                                 labels=[f"{plan} plan"], show_labels=False))
        cs = np.column_stack([self._along(p[:, :2]), p[:, 2]])
        self.stream.log(schema.plan_cspace_path(plan), rr.LineStrips3D([_z0(cs)], colors=PLAN_COLOR, radii=_LINE))
        self.world.include(p[:, :2], pad=self._display_length())
        Contents.note(self.contents.plans, plan)
        self.cspace.include(cs)

    def log_plan_subgoals(self, plan: str, poses, *, tap: int | None = None, t: float | None = None) -> None:
        """Log the poses (k, 3) a planner aimed taps 0..k-1 at, as points labelled by tap."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        if not len(p) or not np.all(np.isfinite(p)):
            raise ValueError("poses: need finite (x, y, theta) rows")
        self._at(self._set_tap(tap), t)
        self.stream.log(schema.plan_subgoals(plan), rr.Points3D(_z0(p[:, :2]), colors=PLAN_COLOR, radii=_DOT,
                                                                labels=[f"aim {k}" for k in range(len(p))],
                                                                show_labels=False))
        self.world.include(p[:, :2])

    def log_plan_cone(self, plan: str, i: int, vertices, *, tap: int | None = None, t: float | None = None) -> None:
        """Log cone ``i`` of a multi-tap chain: a closed polygon (k, 2) in (x, theta) (m, rad)."""
        v = np.asarray(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError("vertices: need at least 3 finite (x, theta) rows")
        self._polygon(schema.plan_cone(plan, i), list(v), CONE_COLOR, f"cone {i}", tap, t)
        Contents.note(self.contents.plans, plan)

    def log_plan_results(self, plan: str, values: Mapping[str, float], text: str | None = None, *,
                         tap: int | None = None, t: float | None = None) -> None:
        """Log a plan's scalars (``plan/{plan}/{quantity}``) and its text (``plan/{plan}/summary``)."""
        self._at(self._set_tap(tap), t)
        for key, value in values.items():
            self.stream.log(schema.plan_result(plan, key), rr.Scalars(float(value)))
        if text is not None:
            self.stream.log(schema.plan_summary(plan), rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN),
                            static=True)
        Contents.note(self.contents.plans, plan)

    # ------------------------------------------------------------------ goals and results
    def log_goal(self, pose, *, tap: int | None = None, t: float | None = None) -> None:
        """Log a goal pose ``(x, y, theta)``: the outline placed there, and its (x, theta) point."""
        if self._body is None:
            raise ValueError("log the object (log_object or log_slide) before a goal")
        g = _vec(pose, 3, "pose")
        self._at(self._set_tap(tap), t)
        self.stream.log(
            schema.GOAL,
            rr.LineStrips3D(
                [_z0(s) for s in self._placed(g)], colors=GOAL_COLOR, radii=_LINE, labels=["goal"], show_labels=False
            ),
        )
        gx = float(self._along(g[:2])[0])
        self.stream.log(
            schema.CSPACE_GOAL,
            rr.Points3D([[gx, g[2], 0.0]], colors=GOAL_COLOR, radii=_DOT, labels=["goal"], show_labels=False),
        )
        self.world.include(g[:2], pad=self._body.footprint.size)
        self.cspace.include([gx, g[2]])

    def log_results(
        self,
        values: Mapping[str, float],
        text: str | None = None,
        *,
        tap: int | None = None,
        t: float | None = None,
    ) -> None:
        """Log scalar results (``results/{name}``, SI units) and an optional markdown summary (static:
        the run's summary, shown whatever the time; a later one replaces it)."""
        self._at(self._set_tap(tap), t)
        for key, value in values.items():
            self.stream.log(schema.result(key), rr.Scalars(float(value)))
        if text is not None:
            self.stream.log(schema.RESULTS_SUMMARY, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN),
                            static=True)

    # ------------------------------------------------------------------ diagnosis
    def log_diagnosis_trial(self, run: str, k: int, trial: str, paths: Mapping[str, np.ndarray],
                            profiles: Mapping[str, tuple], residuals: Mapping[str, float]) -> None:
        """Log one diagnosed trial, the ``k``-th of the run.

        Parameters
        ----------
        run, trial : str
            Path segments naming the diagnosis and the trial.
        paths : mapping
            ``measured`` / ``nominal`` / ``fitted`` -> (n, 2) world footprint-centre paths (m),
            static.
        profiles : mapping
            quantity (``{measured,nominal,fitted}_{speed,omega}``) -> ``(t, values)``: times (s
            from the trial's start, on the ``time`` timeline, with ``tap`` = k) and values (m/s
            or rad/s).
        residuals : mapping
            quantity -> one number for this trial (relative, see docs/rerun.md); the bars of all
            trials are written with :meth:`log_diagnosis_summary`.
        """
        for which, p in paths.items():
            xy = np.asarray(p, dtype=float).reshape(-1, 2)
            self.stream.log(schema.diagnosis_path(run, trial, which),
                            rr.LineStrips3D([_z0(xy)], colors=DIAGNOSIS_COLORS[which], radii=_THIN,
                                            labels=[f"{trial} {which}"], show_labels=False), static=True)
            self.world.include(xy, pad=self._display_length() / 2)
        bars = self._residuals.setdefault(run, {})
        for key, value in residuals.items():
            bars.setdefault(key, []).append(float(value))
        for key, (t, values) in profiles.items():
            path = schema.diagnosis_profile(run, trial, key)
            which = key.split("_")[0]
            self.stream.log(path, rr.SeriesLines(names=which, colors=DIAGNOSIS_COLORS.get(which, REST_COLOR)),
                            static=True)
            t = np.asarray(t, dtype=float)
            self.stream.send_columns(path, indexes=[rr.TimeColumn(schema.TIME, duration=t),
                                                    rr.TimeColumn(schema.TAP, sequence=np.full(len(t), k))],
                                     columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))
        Contents.note(self.contents.diagnoses.setdefault(run, []), trial)

    def log_diagnosis_summary(self, run: str, estimates: Mapping[str, float], text: str) -> None:
        """Log the residual bars of the trials logged so far (one per trial, the nominal model's
        left of the fitted one's), the fitted parameters
        (``diagnosis/{run}/estimates/{parameter}``) and the report text, all static."""
        for key, values in self._residuals.get(run, {}).items():
            which = key.split("_")[0]
            x = np.arange(len(values)) + (-0.2 if which == "nominal" else 0.2)
            self.stream.log(schema.diagnosis_residual(run, key),
                            rr.BarChart(np.asarray(values), abscissa=x, widths=np.full(len(values), 0.4),
                                        color=DIAGNOSIS_COLORS.get(which, REST_COLOR)), static=True)
        for key, value in estimates.items():
            self.stream.log(schema.diagnosis_estimate(run, key), rr.Scalars(float(value)), static=True)
        self.stream.log(schema.diagnosis_report(run), rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN),
                        static=True)
        self.contents.diagnoses.setdefault(run, [])

    # ------------------------------------------------------------------ experiments
    def log_experiment_goal(self, experiment: str, goal, position: float, heading: float) -> None:
        """Log a closed-loop experiment's goal region once (static): the circle of radius
        ``position`` (m) about the goal ``(x, y, theta)`` with the outline at the goal, and the box
        ``|x| <= position``, ``|theta| <= heading`` (rad) about it in (x, theta)."""
        if self._body is None:
            raise ValueError("log the object (log_object) before a goal region")
        g = _vec(goal, 3, "goal")
        a = np.linspace(0.0, 2 * np.pi, 65)
        circle = g[:2] + position * np.column_stack([np.cos(a), np.sin(a)])
        self.stream.log(schema.experiment_goal_region(experiment),
                        rr.LineStrips3D([_z0(circle)] + [_z0(q) for q in self._placed(g)], colors=GOAL_COLOR,
                                        radii=_THIN, labels=["goal region"] * 3, show_labels=False), static=True)
        gx = float(self._along(g[:2])[0])
        box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * [position, heading] + [gx, g[2]]
        self.stream.log(schema.experiment_goal_region(experiment, schema.CSPACE),
                        rr.LineStrips3D([_z0(box)], colors=GOAL_COLOR, radii=_THIN, labels=["tolerance"],
                                        show_labels=False), static=True)
        self.world.include(circle, pad=self._body.footprint.size)
        self.cspace.include(box[:, :2])
        self.contents.experiments.setdefault(experiment, {})

    def log_experiment_trial(self, experiment: str, plan: str, trial: str, executed, observed, planned,
                             errors: Mapping[str, np.ndarray] | None = None) -> None:
        """Log one closed-loop trial tap by tap, on the ``tap`` timeline only (tap k = after k taps).

        Parameters
        ----------
        experiment, plan, trial : str
            Path segments: the experiment, the planner variant, the trial (e.g. ``t007``). Each
            variant has its colour (:data:`VARIANT_COLORS`, in the order variants are first logged).
        executed : array_like, shape (n + 1, 3)
            True poses: the start, then the rest pose after each of the n taps (m, m, rad).
        observed : array_like, shape (n + 1, 3)
            The camera's observation of each of them.
        planned : array_like, shape (n, 2, 3)
            Each tap as planned: the observed pose it was planned from and the predicted rest pose.
        errors : mapping, optional
            metric -> (n + 1,) values after each tap (e.g. ``position_error`` m, ``heading_error`` rad).
        """
        ex = np.asarray(executed, dtype=float).reshape(-1, 3)
        ob = np.asarray(observed, dtype=float).reshape(-1, 3)
        pl = np.asarray(planned, dtype=float).reshape(-1, 2, 3)
        if len(ob) != len(ex) or len(pl) != len(ex) - 1:
            raise ValueError("executed and observed need n + 1 poses, planned n (from, to) pairs")
        variants = self.contents.experiments.setdefault(experiment, {})
        color = np.array(VARIANT_COLORS[list(variants).index(plan) % len(VARIANT_COLORS)] if plan in variants
                         else VARIANT_COLORS[len(variants) % len(VARIANT_COLORS)])
        light = tuple(int(v) for v in color + (255 - color) * 0.5)
        Contents.note(variants.setdefault(plan, []), trial)

        def cs(p):
            return np.column_stack([self._along(p[:, :2]), p[:, 2]])

        for metric in errors or {}:
            self.stream.log(schema.experiment_metric(experiment, plan, trial, metric),
                            rr.SeriesLines(names=plan, colors=tuple(color)), static=True)
        for k in range(len(ex)):
            self._at_tap(k)
            for space, f in ((schema.WORLD, lambda p: p[:, :2]), (schema.CSPACE, cs)):
                self.stream.log(schema.experiment_trial(experiment, plan, trial, "executed", space),
                                rr.LineStrips3D([_z0(f(ex[:k + 1]))], colors=tuple(color), radii=_LINE))
                self.stream.log(schema.experiment_trial(experiment, plan, trial, "observed", space),
                                rr.Points3D(_z0(f(ob[:k + 1])), colors=light, radii=_THIN))
                if k:
                    self.stream.log(schema.experiment_trial(experiment, plan, trial, "planned", space),
                                    rr.LineStrips3D([_z0(f(q)) for q in pl[:k]], colors=light, radii=_THIN))
            for metric, values in (errors or {}).items():
                self.stream.log(schema.experiment_metric(experiment, plan, trial, metric),
                                rr.Scalars(float(np.asarray(values, dtype=float)[k])))
        self.world.include(ex[:, :2], pad=self._display_length() / 2)
        self.cspace.include(cs(ex))

    def log_experiment_results(self, experiment: str, values: Mapping[str, Mapping[str, float]], text: str) -> None:
        """Log each planner variant's summary numbers (``values[plan][quantity]``, at tap 0) and
        the report text (static)."""
        self._at_tap(0)
        for plan, numbers in values.items():
            for key, value in numbers.items():
                self.stream.log(schema.experiment_result(experiment, plan, key), rr.Scalars(float(value)))
        self.stream.log(schema.experiment_summary(experiment), rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN),
                        static=True)
        self.contents.experiments.setdefault(experiment, {})

    # ------------------------------------------------------------------ plans
    def log_ipopt(self, plan: str, progress, *, start: int = 0) -> None:
        """Log an optimiser's progress: ``progress`` rows ``(objective, inf_pr, inf_du)``, one per
        IPOPT iteration, at ``plan/{plan}/ipopt/...`` on the ``iteration`` timeline from ``start``
        (successive solves of one plan continue the count), and all of the plan's rows so far as
        static bars (``plan/{plan}/ipopt_bars/...``: objective, log10 of the infeasibilities)."""
        rows = np.asarray(list(progress), dtype=float).reshape(-1, 3)
        if not len(rows):
            return
        index = [rr.TimeColumn(schema.ITERATION, sequence=int(start) + np.arange(len(rows)))]
        for j, quantity in enumerate(("objective", "inf_pr", "inf_du")):
            self.stream.send_columns(schema.plan_ipopt(plan, quantity), indexes=index,
                                     columns=rr.Scalars.columns(scalars=rows[:, j]))
        self._ipopt.setdefault(plan, []).append(rows)
        every = np.vstack(self._ipopt[plan])
        with np.errstate(divide="ignore"):
            logs = np.log10(np.maximum(np.abs(every[:, 1:]), 1e-300))
        for quantity, values, color in (("objective", every[:, 0], V_COLOR), ("log10_inf_pr", logs[:, 0], IMPULSE_COLOR),
                                        ("log10_inf_du", logs[:, 1], OMEGA_COLOR)):
            self.stream.log(schema.plan_ipopt_bars(plan, quantity), rr.BarChart(values, color=color), static=True)
        Contents.note(self.contents.ipopt, plan)
        Contents.note(self.contents.plans, plan)

    def log_plan(self, plan: str, paths, *, margins=None, ellipses=None) -> None:
        """Log a plan's predicted taps next to the executed (or shot) ones.

        Parameters
        ----------
        plan : str
            Path segment naming the plan (``nlp``, ``exact``, ...).
        paths : sequence of array_like, shape (m_k, 3)
            Per tap, its predicted footprint poses ``(x, y, theta)`` from the pose before the tap
            to the rest pose (an NLP's collocation nodes), world frame, m and rad.
        margins : sequence of float, optional
            Per tap, its robustness margin, the clearance in m (``plan/{plan}/margin`` on the ``tap`` timeline).
        ellipses : sequence of array_like, shape (r, 2), optional
            Per tap, its error ellipse as a ring of (x, theta) configurations.

        Each tap is stamped with its index and the clock; log the shot taps (``log_tap`` with
        their slides) after it, so that both lie on the same ``tap`` stamps.
        """
        all_cspace = []
        for k, poses in enumerate(paths):
            poses = np.asarray(poses, dtype=float).reshape(-1, 3)
            self.log_plan_tap(plan, k, poses, margin=None if margins is None else margins[k],
                              ellipse=None if ellipses is None else ellipses[k])
            all_cspace.append(np.column_stack([self._along(poses[:, :2]), poses[:, 2]]))
        if all_cspace:
            c = np.vstack(all_cspace)
            self._at(self._set_tap(0), None)
            self.stream.log(schema.plan_cspace_path(plan),
                            rr.LineStrips3D([_z0(c)], colors=PLAN_COLOR, radii=_THIN, labels=[plan], show_labels=False))
            self.cspace.include(c)

    def log_plan_tap(self, plan: str, k: int, poses, *, margin: float | None = None, ellipse=None,
                     t: float | None = None) -> None:
        """Log tap ``k`` of a plan: its predicted footprint poses (m, 3) from the pose before it to
        its rest pose (``world/plan/{plan}/taps/{k}/path`` and ``.../rest``), its margin
        (``plan/{plan}/margin``) and its error ellipse, a ring (r, 2) of (x, theta) configurations
        (``cspace/plan/{plan}/ellipses/{k}``), at tap k and time ``t`` (default: the clock)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if len(poses) < 2 or not np.all(np.isfinite(poses)):
            raise ValueError("poses: need at least 2 finite (x, y, theta) rows")
        self._at(self._set_tap(k), t)
        self.stream.log(schema.plan_tap_part(plan, k, "path"),
                        rr.LineStrips3D([_z0(poses[:, :2])], colors=PLAN_COLOR, radii=_THIN, labels=[f"{plan} {k}"],
                                        show_labels=False))
        if self._outline is not None:
            self.stream.log(schema.plan_tap_part(plan, k, "rest"),
                            rr.LineStrips3D([_z0(q) for q in self._placed(poses[-1])], colors=PLAN_COLOR, radii=_THIN))
        self.world.include(poses[:, :2], pad=self._display_length())
        Contents.note(self.contents.plans, plan)
        if margin is not None:
            if plan not in self.contents.margins:
                self.stream.log(schema.plan_margin(plan), rr.SeriesPoints(names="margin", colors=PLAN_COLOR,
                                                                           marker_sizes=6.0), static=True)
                self.contents.margins.append(plan)
            self.stream.log(schema.plan_margin(plan), rr.Scalars(float(margin)))
        if ellipse is not None:
            ring = np.asarray(ellipse, dtype=float)
            ring = np.vstack([ring, ring[:1]])
            self.stream.log(schema.plan_ellipse(plan, k), rr.LineStrips3D([_z0(ring)], colors=SET_COLOR, radii=_THIN))
            self.cspace.include(ring)

    # ------------------------------------------------------------------ helpers
    def _set_tap(self, tap) -> int:
        if tap is not None:
            self.tap = schema.tap_index(tap)
        return self.tap

    def _at(self, k: int, t: float | None) -> None:
        self.stream.set_time(schema.TAP, sequence=k)
        self.stream.set_time(schema.TIME, duration=self.clock if t is None else float(t))

    def _at_tap(self, k: int) -> None:
        """Stamp what follows with tap ``k`` alone (no ``time``: data that have no time of their own)."""
        self.stream.reset_time()
        self.stream.set_time(schema.TAP, sequence=k)

    def _display_length(self) -> float:
        return self._body.footprint.size if self._body is not None else DEFAULT_LENGTH

    def _placed(self, pose) -> list[np.ndarray]:
        """The outline strips moved to ``pose`` (world frame)."""
        c, s = np.cos(pose[2]), np.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        return [strip @ rot.T + pose[:2] for strip in self._outline]


def _z0(p) -> np.ndarray:
    """Plane points (..., 2) lifted to z = 0."""
    p = np.asarray(p, dtype=float)
    return np.concatenate([p, np.zeros(p.shape[:-1] + (1,))], axis=-1)


def _vec(v, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: need {n} finite numbers (got {v!r})")
    return a


def _rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
