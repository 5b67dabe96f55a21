"""Animated passenger: rigid segments, joints, seat and (coupled runs) car and road.

:func:`animate` draws a :class:`ridecore.TimeResponse` of the passenger
(:meth:`passenger_ocp.PassengerModel.simulate`, an OCP's verifying re-simulation) or of
the coupled car and passenger (:meth:`passenger_ocp.coupling.CoupledModel.simulate`,
signals prefixed ``vehicle_`` / ``passenger_``) frame by frame and writes a GIF (Pillow)
or an MP4 (when ffmpeg is installed). Several responses (e.g. the initial and the
optimized design, :func:`design_responses`) are drawn side by side on the same time base.

What is drawn
-------------
* the eight rigid segments (pelvis, L5..L1, thorax, head) at their simulated position
  and orientation, each as the convex outline of its material points (centre of mass,
  joint points, muscle and backrest-contact points of the model's geometry), the head as
  a disc; the joints as dots; the passive muscles as lines (darker under tension);
* the seat: seat pan, the hip cushion (its top follows the seat mass, i.e. the cushion
  compression), the seat mass, the two backrest pads (their surface follows the pad
  compression) and the backrest board at the recline angle ``beta``;
* coupled runs, above the passenger: the car body at its heave and pitch, both wheels
  at their heave on the road (the road elevation seen by the tyres), the passenger and
  seat at true scale at the seat base; the view follows the car.

The passenger close-up is drawn in the seat-base frame with the direction of travel to
the right (the passenger faces forward). ``exaggerate`` magnifies the passenger's motion
relative to the seat base (every body position, angle and contact compression is drawn
as its first-frame value plus ``exaggerate`` times its change); the car is drawn to
scale.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from ..errors import ParameterError, SignalError
from ..names import BACKREST_BODY, BACKREST_CONTACTS, BODIES, JOINT_BODIES, JOINTS, MUSCLE_BODY, \
    MUSCLES
from . import style

if TYPE_CHECKING:
    from matplotlib.artist import Artist

    from ridecore.response import TimeResponse

    from ..coupling import CoupledModel
    from ..model import PassengerModel
    from ..ocp.result import DesignResult

__all__ = ["animate", "Animation", "design_responses", "frame_times", "ffmpeg_available"]

_SEG_FILL = "#EADCC0"
_SEG_EDGE = "#8C6D3F"
_HEAD_FILL = "#F1E4CC"
_JOINT = "#1f3b73"
_MUSCLE = "#B2182B"
_CUSHION = "#9ECAE1"
_SEAT_MASS = "#3F6F9F"
_PAD = "#FDAE6B"
_FRAME = "#5A5A5A"
_CAR = "#BFD3E6"
_CAR_EDGE = "#2F4F6F"
_GROUND = "#D9D9D9"

#: Visual sizes of the seat and the car (m): they are not part of the model.
SEAT_DRAWING = {"cushion_depth": 0.08, "seat_mass_depth": 0.012, "pan_depth": 0.02,
                "pan_front": -0.42, "pan_back": 0.10, "pad_half_height": 0.06,
                "pad_depth": 0.035, "board_depth": 0.02}
CAR_DRAWING = {"wheel_radius": 0.31, "front_overhang": 0.9, "rear_overhang": 0.85,
               "floor": 0.30, "roof": 1.45, "view_half_width": 3.4}

def ffmpeg_available() -> bool:
    """True when matplotlib finds ffmpeg (needed for MP4 files)."""
    from matplotlib import animation

    return animation.writers.is_available("ffmpeg")


def frame_times(t0: float, t1: float, *, fps: float = 25.0,
                slowdown: float = 1.0) -> np.ndarray:
    """Simulation times of the frames of an animation of ``[t0, t1]``.

    The animation lasts ``(t1 - t0) * slowdown`` seconds at ``fps`` frames per second:
    ``round((t1 - t0) * slowdown * fps)`` frames (at least 1), frame ``k`` showing
    ``t0 + k (t1 - t0) / n``.
    """
    n = max(1, int(round((t1 - t0) * slowdown * fps)))
    return t0 + (t1 - t0) * np.arange(n) / n


# ------------------------------------------------------------------------------------------
# geometry of the passenger and the seat (seat-base frame: x rearward, z up)
# ------------------------------------------------------------------------------------------
def _hull(points):
    """Convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _rotate(theta, offsets):
    c, s = math.cos(theta), math.sin(theta)
    offsets = np.atleast_2d(offsets)
    return np.column_stack([c * offsets[:, 0] - s * offsets[:, 1],
                            s * offsets[:, 0] + c * offsets[:, 1]])


class _Passenger:
    """Material points of every segment, in body frames, from the model's geometry."""

    def __init__(self, geom):
        self.geom = geom
        pts = {b: [np.zeros(2)] for b in BODIES}
        self.joint_offsets = {}
        for j in JOINTS:
            bot, top = JOINT_BODIES[j]
            o_bot, o_top = geom["joint"][j]
            pts[top].append(np.asarray(o_top))
            if bot != "seat":
                pts[bot].append(np.asarray(o_bot))
            self.joint_offsets[j] = (top, np.asarray(o_top))
        self.muscles = {}
        for m in MUSCLES:
            o_v, o_p = geom["muscle"][m]
            pts[MUSCLE_BODY[m]].append(np.asarray(o_v))
            pts["pelvis"].append(np.asarray(o_p))
            self.muscles[m] = (MUSCLE_BODY[m], np.asarray(o_v), np.asarray(o_p))
        self.backrest = {}
        for c in BACKREST_CONTACTS:
            o_b, anchor = geom["back"][c]
            pts[BACKREST_BODY[c]].append(np.asarray(o_b))
            self.backrest[c] = (BACKREST_BODY[c], np.asarray(o_b), np.asarray(anchor))
        self.points = {b: np.array(v) for b, v in pts.items()}
        neck_top = geom["joint"]["neck"][1]
        self.head_radius = 0.85 * float(np.hypot(*neck_top))
        self._disc = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 33)[:-1]),
                                      np.sin(np.linspace(0, 2 * np.pi, 33)[:-1])])

    def shapes(self, s, beta):
        """Every shape of one frame, base-frame coordinates: ``{name: (N, 2) array}``.

        ``s`` maps ``<body>_x|z|theta``, ``cushion_q`` and ``<pad>_q`` to numbers.
        """
        out = {}
        pose = {b: (np.array([s[f"{b}_x"], s[f"{b}_z"]]), s[f"{b}_theta"]) for b in BODIES}

        def world(b, offsets):
            r, th = pose[b]
            return r + _rotate(th, offsets)

        for b in BODIES:
            if b == "head":
                r, _th = pose[b]
                out["seg_head"] = r + self.head_radius * self._disc
                out["neck_link"] = np.vstack([r, world("head", self.joint_offsets["neck"][1])])
            else:
                out[f"seg_{b}"] = _hull(world(b, self.points[b]))
        out["joints"] = np.vstack([world(b, o) for b, o in
                                   (self.joint_offsets[j] for j in JOINTS)])
        out["com"] = np.vstack([pose[b][0] for b in BODIES])
        for m, (b, o_v, o_p) in self.muscles.items():
            out[f"muscle_{m}"] = np.vstack([world(b, o_v), world("pelvis", o_p)])
        d = SEAT_DRAWING
        zs = -s["cushion_q"]
        zm = zs - d["seat_mass_depth"]
        z_pan = -d["cushion_depth"]
        xb, xf = d["pan_back"], d["pan_front"]
        out["seat_mass"] = np.array([[xb, zm], [xf, zm], [xf, zs], [xb, zs]])
        out["cushion"] = np.array([[xb, z_pan], [xf, z_pan], [xf, zm], [xb, zm]])
        out["seat_pan"] = np.array([[xb, z_pan - d["pan_depth"]], [xf, z_pan - d["pan_depth"]],
                                    [xf, z_pan], [xb, z_pan]])
        n = np.array([math.cos(beta), -math.sin(beta)])       # into the backrest
        tv = np.array([math.sin(beta), math.cos(beta)])       # along it, upwards
        backs = []
        for c, (_b, _o, anchor) in self.backrest.items():
            surf = anchor + max(s[f"{c}_q"], 0.0) * n
            back = anchor + d["pad_depth"] * n
            h = d["pad_half_height"]
            out[f"pad_{c}"] = np.array([surf - h * tv, back - h * tv, back + h * tv,
                                        surf + h * tv])
            backs.append(back)
        lo = min(backs, key=lambda p: p @ tv) - 1.6 * d["pad_half_height"] * tv
        hi = max(backs, key=lambda p: p @ tv) + 2.2 * d["pad_half_height"] * tv
        # the board runs along the line through the pads' backs (perpendicular to n)
        base = np.mean(backs, axis=0)
        lo = base + ((lo - base) @ tv) * tv
        hi = base + ((hi - base) @ tv) * tv
        bd = d["board_depth"] * n
        out["board"] = np.array([lo, lo + bd, hi + bd, hi])
        return out


#: Shapes drawn as filled polygons: name -> (fill, edge, zorder).
def _polygon_styles():
    st = {f"seg_{b}": (_SEG_FILL, _SEG_EDGE, 5) for b in BODIES if b != "head"}
    st["seg_head"] = (_HEAD_FILL, _SEG_EDGE, 5)
    st.update({"seat_pan": (_FRAME, _FRAME, 2), "cushion": (_CUSHION, "#4F8CB8", 2),
               "seat_mass": (_SEAT_MASS, _SEAT_MASS, 3), "board": (_FRAME, _FRAME, 2)})
    st.update({f"pad_{c}": (_PAD, "#C4621B", 3) for c in BACKREST_CONTACTS})
    return st


# ------------------------------------------------------------------------------------------
# responses: what to draw, interpolated at the frame times
# ------------------------------------------------------------------------------------------
class _Track:
    """One response prepared for drawing: the signals of the passenger (and car) at the
    frame times, the passenger's motion exaggerated about its first frame."""

    def __init__(self, res, times, *, geom, beta, vehicle_params, exaggerate, label):
        self.res = res
        self.label = label
        self.coupled = any(n.startswith("vehicle_") for n in res.state_names)
        pre = "passenger_" if self.coupled else ""
        need = [f"{b}_{c}" for b in BODIES for c in ("x", "z", "theta")]
        need += ["cushion_q"] + [f"{c}_q" for c in BACKREST_CONTACTS]
        missing = [pre + n for n in need if pre + n not in res]
        if missing:
            raise SignalError(f"{label}: the response lacks the passenger's configuration "
                              f"signals {', '.join(missing[:6])}{' ...' if len(missing) > 6 else ''}"
                              "; animate needs a passenger (or coupled) simulation")
        t = np.asarray(res.t)
        self.s = {}
        for n in need:
            v = np.interp(times, t, np.asarray(res[pre + n], dtype=float))
            self.s[n] = v[0] + exaggerate * (v - v[0])
        self.forces = {}
        for n in [f"{m}_force" for m in MUSCLES] + [f"{c}_force" for c in BACKREST_CONTACTS] \
                + ["cushion_force"]:
            if pre + n in res:
                self.forces[n] = np.interp(times, t, np.asarray(res[pre + n], dtype=float))
        self.beta = beta
        self.vehicle = None
        if self.coupled:
            vn = ["z_body", "pitch", "z_wheel_f", "z_wheel_r", "distance"]
            miss = [f"vehicle_{n}" for n in vn if f"vehicle_{n}" not in res]
            if miss:
                raise SignalError(f"{label}: a coupled response needs {', '.join(miss)}")
            self.vehicle = {n: np.interp(times, t, np.asarray(res[f"vehicle_{n}"], dtype=float))
                            for n in vn}
            self.vp = vehicle_params
            L = vehicle_params["a"] + vehicle_params["b"]
            dist = np.asarray(res["vehicle_distance"], dtype=float)
            xs, zs = [], []
            for name, shift in (("vehicle_road_f", 0.0), ("vehicle_road_r", -L)):
                if name in res:
                    xs.append(dist + shift)
                    zs.append(np.asarray(res[name], dtype=float))
            if xs:
                x = np.concatenate(xs)
                z = np.concatenate(zs)
                order = np.argsort(x, kind="stable")
                self.road = (x[order], z[order])
            else:
                self.road = (np.array([dist.min() - L, dist.max()]), np.zeros(2))

    def state(self, k):
        return {n: float(v[k]) for n, v in self.s.items()}


def _param(res, names, name, default):
    """Parameter ``name`` of a response's ``p`` (by the model's parameter names)."""
    p = getattr(res, "p", None)
    if p is None or name not in names:
        return default
    i = names.index(name)
    return float(p[i]) if i < len(p) else default


# ------------------------------------------------------------------------------------------
# the figure
# ------------------------------------------------------------------------------------------
class Animation:
    """An animation of one or more responses: the figure, its frames and writers.

    Made by :func:`animate` (whose keyword arguments the constructor takes, with the
    responses and their labels as lists); ``draw(k)`` shows frame ``k``, :meth:`save`
    writes a GIF or MP4, :meth:`to_jshtml` (via matplotlib) embeds it in a notebook.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    times : numpy.ndarray
        Simulation time of every frame (s).
    fps : float
        Frames per second of the written file.
    panels : list of dict
        Per response: ``{'label', 'passenger': Axes, 'car': Axes or None}``.
    """

    def __init__(self, responses: Sequence[TimeResponse], labels: Sequence[str], *,
                 fps: float, slowdown: float, t_range: tuple[float, float] | None,
                 exaggerate: float, model: PassengerModel | CoupledModel | None,
                 trace: str | None, ghost: bool, dpi: float, title: str | None,
                 width: float | None) -> None:
        from matplotlib import rc_context
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Polygon

        from ..model import PassengerModel
        from ..parameters import PassengerParameters

        self.fps = float(fps)
        self.slowdown = float(slowdown)
        self.dpi = dpi
        t0 = max(float(r.t[0]) for r in responses)
        t1 = min(float(r.t[-1]) for r in responses)
        if t_range is not None:
            a, b = t_range
            if not (t0 <= a < b <= t1 + 1e-12):
                raise ParameterError(f"t_range ({a:g}, {b:g}) s must lie inside the responses' "
                                     f"common time span [{t0:g}, {t1:g}] s with start < end")
            t0, t1 = float(a), float(b)
        if not t1 > t0:
            raise ParameterError(f"the responses share no time span (common span "
                                 f"[{t0:g}, {t1:g}] s)")
        self.times = frame_times(t0, t1, fps=fps, slowdown=slowdown)
        if isinstance(model, PassengerModel):
            pmodel = model
        elif model is not None and hasattr(model, "passenger"):
            pmodel = model.passenger
        elif model is None:
            pmodel = None
        else:
            raise ParameterError(f"model must be a PassengerModel or CoupledModel, got "
                                 f"{type(model).__name__}")
        geom = pmodel._geom if pmodel is not None else \
            PassengerModel._geometry_constants(PassengerParameters().geometry)
        p_names = list(pmodel.p_names if pmodel is not None
                       else PassengerParameters().vector_names())
        beta0 = pmodel.params.beta if pmodel is not None else PassengerParameters().beta
        car = getattr(model, "car", None)
        self.passenger = _Passenger(geom)
        self.tracks = []
        for r, lab in zip(responses, labels):
            coupled = any(n.startswith("vehicle_") for n in r.state_names)
            vparams, names = None, p_names
            if coupled:
                import vehicle

                vp = car.params if car is not None else vehicle.HalfCarParameters()
                vnames = list(vp.field_names())
                vparams = {n: _param(r, vnames, n, getattr(vp, n))
                           for n in ("a", "b", "x_seat", "z_seat", "h_cg")}
                names = vnames + p_names
            self.tracks.append(_Track(r, self.times, geom=geom,
                                      beta=_param(r, names, "beta", beta0),
                                      vehicle_params=vparams, exaggerate=exaggerate,
                                      label=lab))
        coupled = any(tr.coupled for tr in self.tracks)
        ncol = len(self.tracks)
        rows = (["car"] if coupled else []) + ["passenger"] + (["trace"] if trace else [])
        heights = {"car": 2.2, "passenger": 3.6, "trace": 1.5}
        colw = width if width is not None else (4.6 if ncol == 1 else 3.8)
        with rc_context(style.RC):
            fig = Figure(figsize=(colw * ncol, sum(heights[r] for r in rows) + 0.5), dpi=dpi,
                         layout="constrained")
            FigureCanvasAgg(fig)
            gs = fig.add_gridspec(len(rows), ncol, height_ratios=[heights[r] for r in rows])
            self.figure = fig
            self.panels = []
            self._artists = []
            pstyles = _polygon_styles()
            first = [tr.state(0) for tr in self.tracks]
            shapes0 = [self.passenger.shapes(s, tr.beta) for s, tr in zip(first, self.tracks)]
            lim = self._passenger_limits()
            share = None
            for c, tr in enumerate(self.tracks):
                panel = {"label": tr.label, "car": None}
                art: dict[str, dict[str, Any]] = {"p": {}, "c": {}}
                if coupled:
                    axc = fig.add_subplot(gs[rows.index("car"), c])
                    panel["car"] = axc
                    self._setup_car_axes(axc, tr, art["c"], pstyles, shapes0[c])
                    axc.set_title(tr.label)
                axp = fig.add_subplot(gs[rows.index("passenger"), c], sharex=share,
                                      sharey=share)
                share = share or axp
                panel["passenger"] = axp
                axp.set_aspect("equal")
                axp.set_xlim(*lim[0])
                axp.set_ylim(*lim[1])
                style.label(axp, "forward (seat-base frame)", "m", axis="x")
                if c == 0:
                    style.label(axp, "up", "m")
                if not coupled:
                    axp.set_title(tr.label)
                if ghost:
                    for name, pts in shapes0[c].items():
                        if name.startswith("seg_"):
                            axp.add_patch(Polygon(self._flip(pts), closed=True, fill=False,
                                                  ec="0.75", lw=0.8, ls="--", zorder=1))
                for name, pts in shapes0[c].items():
                    if name in pstyles:
                        fc, ec, z = pstyles[name]
                        art["p"][name] = axp.add_patch(Polygon(self._flip(pts), closed=True,
                                                               fc=fc, ec=ec, lw=1.0, zorder=z))
                    elif name.startswith("muscle_") or name == "neck_link":
                        (art["p"][name],) = axp.plot(*self._flip(pts).T, color=_MUSCLE
                                                     if name != "neck_link" else _SEG_EDGE,
                                                     lw=1.0 if name != "neck_link" else 2.5,
                                                     alpha=0.35 if name != "neck_link" else 1,
                                                     zorder=4 if name != "neck_link" else 4.5)
                art["p"]["joints"] = axp.scatter(*self._flip(shapes0[c]["joints"]).T, s=12,
                                                 c=_JOINT, zorder=7, linewidths=0)
                self.panels.append(panel)
                self._artists.append(art)
            self.trace_axes = None
            if trace:
                axt = fig.add_subplot(gs[rows.index("trace"), :])
                self.trace_axes = axt
                self._cursor = axt.axvline(self.times[0], color="k", lw=0.8)
                for k, tr in enumerate(self.tracks):
                    if trace not in tr.res:
                        raise SignalError(f"{tr.label}: no signal {trace!r} to trace")
                    role = "initial" if k == 0 and ncol == 2 else "optimal"
                    kw = dict(style.DESIGN_STYLE[role])
                    kw["label"] = tr.label
                    if ncol > 2:
                        kw.update(color=f"C{k}", ls="-")
                    axt.plot(tr.res.t, tr.res[trace], **kw)
                axt.set_xlim(self.times[0], t1)
                style.label(axt, "time t", "s", axis="x")
                style.label(axt, trace, tr.res.unit(trace))
                axt.legend(loc="upper right")
            note = []
            if exaggerate != 1.0:
                note.append(f"passenger motion x{exaggerate:g}")
            if slowdown != 1.0:
                note.append(f"{slowdown:g}x slower than real time")
            self._title = (title + "   " if title else "") + \
                ("(" + ", ".join(note) + ")   " if note else "")
            self._suptitle = fig.suptitle(self._title + f"t = {self.times[0]:.3f} s")
        self.draw(0)
        # lay the figure out once, then keep the axes where they are: every frame has the
        # same layout, and constrained layout on every frame would triple the time per frame
        fig.canvas.draw()
        fig.set_layout_engine("none")

    # ---- coordinate maps ---------------------------------------------------------------
    @staticmethod
    def _flip(pts):
        """Seat-base frame (x rearward, z up) -> close-up view (forward right, up)."""
        pts = np.atleast_2d(pts)
        return np.column_stack([-pts[:, 0], pts[:, 1]])

    @staticmethod
    def _car_frame(tr, k):
        """World position of the CG, body axes e_x, e_z and the seat base H at frame k."""
        v, vp = tr.vehicle, tr.vp
        th = v["pitch"][k]
        ex = np.array([math.cos(th), math.sin(th)])
        ez = np.array([-math.sin(th), math.cos(th)])
        cg = np.array([v["distance"][k] - vp["a"], vp["h_cg"] + v["z_body"][k]])
        H = cg + vp["x_seat"] * ex + vp["z_seat"] * ez
        return cg, ex, ez, H

    def _to_world(self, tr, k, pts):
        """Seat-base frame points -> world (X forward, Z up) in the car at frame k."""
        _cg, ex, ez, H = self._car_frame(tr, k)
        pts = np.atleast_2d(pts)
        return H + np.outer(-pts[:, 0], ex) + np.outer(pts[:, 1], ez)

    def _passenger_limits(self):
        lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
        for tr in self.tracks:
            for k in np.unique(np.linspace(0, len(self.times) - 1, 12).astype(int)):
                for pts in self.passenger.shapes(tr.state(k), tr.beta).values():
                    f = self._flip(pts)
                    lo = np.minimum(lo, f.min(axis=0))
                    hi = np.maximum(hi, f.max(axis=0))
        pad = 0.06
        return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)

    # ---- car ---------------------------------------------------------------------------
    def _car_outline(self, tr):
        vp, d = tr.vp, CAR_DRAWING
        a, b, h = vp["a"], vp["b"], vp["h_cg"]
        xr, xf = -(b + d["rear_overhang"]), a + d["front_overhang"]
        zb, zt = d["floor"] - h, d["roof"] - h
        return np.array([[xr, zb], [xf, zb], [xf, zb + 0.42], [xf - 0.2, zb + 0.52],
                         [0.55 * a, zb + 0.58], [0.05 * a, zt], [-0.7 * b, zt],
                         [xr + 0.25, zb + 0.62], [xr, zb + 0.55]])

    def _setup_car_axes(self, ax, tr, art, pstyles, shapes0):
        from matplotlib.patches import Circle, Polygon

        rx, rz = tr.road
        ax.set_aspect("equal")
        ax.fill_between(rx, rz, rz.min() - 1.0, color=_GROUND, zorder=0, lw=0)
        ax.plot(rx, rz, color=style.COLORS["road"], lw=1.2, zorder=1)
        ax.set_ylim(min(-0.15, rz.min() - 0.1), CAR_DRAWING["roof"] + max(0.25, rz.max()))
        style.label(ax, "distance along the road X", "m", axis="x")
        style.label(ax, "height Z", "m")
        art["body"] = ax.add_patch(Polygon(self._car_outline(tr), closed=True, fc=_CAR,
                                           ec=_CAR_EDGE, lw=1.2, alpha=0.55, zorder=2))
        R = CAR_DRAWING["wheel_radius"]
        art["wheels"] = [ax.add_patch(Circle((0, R), R, fc="#333333", ec="k", zorder=3))
                         for _ in range(2)]
        art["hubs"] = [ax.add_patch(Circle((0, R), 0.35 * R, fc="#BBBBBB", ec="k", zorder=3.5))
                       for _ in range(2)]
        art["struts"] = [ax.plot([], [], color="k", lw=1.5, zorder=2.5)[0] for _ in range(2)]
        art["pass"] = {}
        for name, pts in shapes0.items():
            if name in pstyles:
                fc, ec, z = pstyles[name]
                art["pass"][name] = ax.add_patch(Polygon(pts, closed=True, fc=fc, ec=ec, lw=0.5,
                                                         zorder=4 + z / 10))

    def _draw_car(self, tr, art, shapes, k):
        vp, v = tr.vp, tr.vehicle
        cg, ex, ez, _H = self._car_frame(tr, k)
        outline = self._car_outline(tr)
        art["body"].set_xy(cg + np.outer(outline[:, 0], ex) + np.outer(outline[:, 1], ez))
        R = CAR_DRAWING["wheel_radius"]
        X_f = v["distance"][k]
        for i, (X, z) in enumerate(((X_f, v["z_wheel_f"][k]),
                                    (X_f - vp["a"] - vp["b"], v["z_wheel_r"][k]))):
            c = (X, R + z)
            art["wheels"][i].center = c
            art["hubs"][i].center = c
            top = cg + (vp["a"] if i == 0 else -vp["b"]) * ex \
                + (CAR_DRAWING["floor"] + 0.15 - vp["h_cg"]) * ez
            art["struts"][i].set_data([c[0], top[0]], [c[1], top[1]])
        for name, patch in art["pass"].items():
            patch.set_xy(self._to_world(tr, k, shapes[name]))
        half = CAR_DRAWING["view_half_width"]
        ax = art["body"].axes
        ax.set_xlim(cg[0] - half, cg[0] + half)

    # ---- frames ------------------------------------------------------------------------
    def draw(self, k: int) -> list[Artist]:
        """Show frame ``k`` (0 <= k < number of frames); returns the changed artists."""
        if not 0 <= k < len(self.times):
            raise ParameterError(f"frame {k} out of range 0..{len(self.times) - 1}")
        changed = []
        for tr, art in zip(self.tracks, self._artists):
            shapes = self.passenger.shapes(tr.state(k), tr.beta)
            for name, a in art["p"].items():
                if name == "joints":
                    a.set_offsets(self._flip(shapes["joints"]))
                elif hasattr(a, "set_xy"):
                    a.set_xy(self._flip(shapes[name]))
                else:
                    a.set_data(*self._flip(shapes[name]).T)
                    if name.startswith("muscle_"):
                        f = tr.forces.get(name[len("muscle_"):] + "_force")
                        if f is not None:
                            a.set_alpha(0.95 if f[k] > 1e-3 else 0.3)
                            a.set_linewidth(1.6 if f[k] > 1e-3 else 0.8)
                changed.append(a)
            if tr.coupled:
                self._draw_car(tr, art["c"], shapes, k)
        if self.trace_axes is not None:
            self._cursor.set_xdata([self.times[k], self.times[k]])
        self._suptitle.set_text(self._title + f"t = {self.times[k]:.3f} s")
        return changed

    def __len__(self):
        return len(self.times)

    def frame_rgb(self, k: int) -> np.ndarray:
        """Frame ``k`` rendered as an RGB ``uint8`` array (rows top to bottom)."""
        self.draw(k)
        self.figure.canvas.draw()
        return np.asarray(self.figure.canvas.buffer_rgba())[:, :, :3].copy()

    def pixel(self, column: int, x: float, z: float) -> tuple[int, int]:
        """Image pixel ``(row, col)`` where the close-up of response ``column`` draws the
        seat-base-frame point ``(x, z)`` (m) in a rendered frame."""
        ax = self.panels[column]["passenger"]
        px, py = ax.transData.transform((-x, z))
        height = self.figure.canvas.get_width_height()[1]
        return int(round(height - py)), int(round(px))

    def save(self, path: str | os.PathLike[str], *,
             progress: Callable[[int, int], object] | None = None) -> Path:
        """Write every frame to ``path``: ``.gif`` (Pillow; frame durations are stored in
        1/100 s) or ``.mp4`` (ffmpeg, H.264). Returns the path.

        Parameters
        ----------
        path : str or pathlib.Path
        progress : callable, optional
            ``progress(k, n)`` after each frame.

        Raises
        ------
        ParameterError
            Another suffix, or ``.mp4`` without ffmpeg.
        """
        path = Path(path)
        kind = path.suffix.lower()
        if kind not in (".gif", ".mp4"):
            raise ParameterError(f"animation file {str(path)!r}: the suffix must be .gif or "
                                 ".mp4")
        n = len(self.times)
        if kind == ".mp4":
            if not ffmpeg_available():
                raise ParameterError("writing an MP4 needs ffmpeg, which is not installed; "
                                     "write a .gif instead")
            from matplotlib import animation

            writer = animation.FFMpegWriter(fps=self.fps, codec="h264",
                                            extra_args=["-pix_fmt", "yuv420p"])
            with writer.saving(self.figure, str(path), dpi=self.dpi):
                for k in range(n):
                    self.draw(k)
                    writer.grab_frame()
                    if progress:
                        progress(k + 1, n)
            return path
        from PIL import Image

        frames = []
        for k in range(n):
            img = Image.fromarray(self.frame_rgb(k))
            frames.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=255))
            if progress:
                progress(k + 1, n)
        frames[0].save(path, save_all=True, append_images=frames[1:],
                       duration=max(10, int(round(1000.0 / self.fps / 10.0)) * 10), loop=0,
                       optimize=False, disposal=1)
        return path

    def to_jshtml(self) -> str:
        """The animation as HTML/JavaScript (matplotlib's ``to_jshtml``)."""
        from matplotlib.animation import FuncAnimation

        anim = FuncAnimation(self.figure, self.draw, frames=len(self.times),
                             interval=1000.0 / self.fps, blit=False)
        return anim.to_jshtml(fps=self.fps)

    def close(self) -> None:
        """Free the figure's drawing buffers."""
        self.figure.clear()


def _as_responses(result, labels, scenario):
    """``(responses, labels)`` from a response, a file, a sequence of them or a
    DesignResult (initial and optimized)."""
    from ridecore.response import TimeResponse

    if hasattr(result, "verification") and hasattr(result, "problem"):
        resp = design_responses(result, scenario=scenario)
        return list(resp.values()), list(labels or resp)
    items = list(result) if isinstance(result, (list, tuple)) else [result]
    out = []
    for it in items:
        if isinstance(it, (str, Path)):
            it = TimeResponse.load(it)
        if not isinstance(it, TimeResponse):
            raise ParameterError(f"animate takes TimeResponse objects, saved responses (.npz), "
                                 f"or a DesignResult, got {type(it).__name__}")
        out.append(it)
    if not out:
        raise ParameterError("animate needs at least one response")
    if labels is None:
        labels = [r.name or f"response {i + 1}" for i, r in enumerate(out)]
        if len(out) == 2 and len(set(labels)) == 1:
            labels = ["initial", "optimized"]
    labels = [str(x) for x in labels]
    if len(labels) != len(out):
        raise ParameterError(f"{len(labels)} labels for {len(out)} responses")
    return out, labels


def design_responses(result: DesignResult, *,
                     scenario: str | None = None) -> dict[str, TimeResponse]:
    """The verified re-simulations of a design result: ``{'initial': TimeResponse,
    'optimized': TimeResponse}`` for one scenario (default the first).

    Works for :class:`passenger_ocp.ocp.DesignResult` (``verification[design][scenario]``)
    and the speed planner's result (``verification[design]``; the constant-speed drive
    when there is one in place of the initial guess).

    Raises
    ------
    ParameterError
        The result has no verification, or ``scenario`` is unknown.
    """
    ver = getattr(result, "verification", None) or {}
    if not ver.get("optimal"):
        raise ParameterError("the design result has no verified re-simulation (solved "
                             "with verify=False?)")
    out = {}
    for design, key in (("initial", "initial"), ("optimized", "optimal")):
        v = ver[key]
        if hasattr(v, "items"):
            names = list(v)
            scen = names[0] if scenario is None else scenario
            if scen not in v:
                raise ParameterError(f"unknown scenario {scen!r}; scenarios: "
                                     f"{', '.join(names)}")
            v = v[scen]
        out[design] = v.result
    cs = getattr(result, "constant_speed", None)
    if cs is not None:
        out = {"constant speed": cs.result, "optimized": out["optimized"]}
    return out


@overload
def animate(result: (TimeResponse | str | Path | DesignResult
                     | Sequence[TimeResponse | str | Path]),
            path: None = ..., *, fps: float = ..., slowdown: float = ...,
            t_range: tuple[float, float] | None = ..., exaggerate: float = ...,
            labels: Sequence[str] | None = ..., scenario: str | None = ...,
            model: PassengerModel | CoupledModel | None = ..., trace: str | None = ...,
            ghost: bool = ..., dpi: float = ..., title: str | None = ...,
            width: float | None = ...,
            progress: Callable[[int, int], object] | None = ...) -> Animation: ...
@overload
def animate(result: (TimeResponse | str | Path | DesignResult
                     | Sequence[TimeResponse | str | Path]),
            path: str | os.PathLike[str], *, fps: float = ..., slowdown: float = ...,
            t_range: tuple[float, float] | None = ..., exaggerate: float = ...,
            labels: Sequence[str] | None = ..., scenario: str | None = ...,
            model: PassengerModel | CoupledModel | None = ..., trace: str | None = ...,
            ghost: bool = ..., dpi: float = ..., title: str | None = ...,
            width: float | None = ...,
            progress: Callable[[int, int], object] | None = ...) -> Path: ...
def animate(result: (TimeResponse | str | Path | DesignResult
                     | Sequence[TimeResponse | str | Path]),
            path: str | os.PathLike[str] | None = None, *, fps: float = 25.0,
            slowdown: float = 1.0, t_range: tuple[float, float] | None = None,
            exaggerate: float = 1.0, labels: Sequence[str] | None = None,
            scenario: str | None = None, model: PassengerModel | CoupledModel | None = None,
            trace: str | None = None, ghost: bool = True, dpi: float = 80.0,
            title: str | None = None, width: float | None = None,
            progress: Callable[[int, int], object] | None = None) -> Path | Animation:
    """Animate the passenger (and car) of one or more simulations.

    Parameters
    ----------
    result : TimeResponse, str/Path of a saved response, a sequence of these, or a design
        result
        What to draw; several are drawn side by side on their common time span. A
        :class:`~passenger_ocp.ocp.DesignResult` (or a speed-planning result) gives its
        initial and optimized designs (:func:`design_responses`).
    path : str or pathlib.Path, optional
        ``.gif`` or ``.mp4`` file to write. Without it the :class:`Animation` is returned
        unsaved (``draw(k)``, ``to_jshtml()``).
    fps : float, optional, keyword-only
        Frames per second of the file (default 25).
    slowdown : float, optional, keyword-only
        Playback slower than real time by this factor (default 1 = real time; 4 plays
        one simulated second in four).
    t_range : (float, float), optional, keyword-only
        Simulated time span to draw (s; default the responses' common span).
    exaggerate : float, optional, keyword-only
        Magnification of the passenger's motion relative to the seat base (default 1).
    labels : sequence of str, optional, keyword-only
        Column titles (default the responses' names; ``initial`` / ``optimized`` for
        designs).
    scenario : str, optional, keyword-only
        The scenario of a design result (default its first).
    model : PassengerModel or CoupledModel, optional, keyword-only
        Geometry and nominal parameters (default the 'paper' passenger and the default
        half-car; the recline ``beta`` and the car's dimensions are read from each
        response's ``p`` when it has one).
    trace : str, optional, keyword-only
        A signal drawn below the animation with a moving time cursor.
    ghost : bool, optional, keyword-only
        Outline of the first frame's posture (default True).
    dpi : float, optional, keyword-only
        Resolution of the frames (default 80: a 4.6 x 4.1 in column is 368 x 328 pixels).
    title : str, optional, keyword-only
    width : float, optional, keyword-only
        Width of one column (in).
    progress : callable, optional, keyword-only
        ``progress(k, n)`` after each written frame.

    Returns
    -------
    pathlib.Path or Animation
        The file written, or the animation when ``path`` is None.

    Raises
    ------
    ParameterError
        Unknown option, bad values, a suffix other than .gif/.mp4, MP4 without ffmpeg.
    SignalError
        A response without the passenger's configuration states.

    Examples
    --------
    >>> import numpy as np
    >>> from passenger_ocp import PassengerModel
    >>> m = PassengerModel()
    >>> t = np.linspace(0.0, 0.4, 201)
    >>> res = m.simulate(t, np.zeros((t.size, 3)), x0=m.equilibrium().x)
    >>> animate(res, "/tmp/still.gif", fps=10)        # doctest: +SKIP
    PosixPath('/tmp/still.gif')
    """
    fps = _positive(fps, "fps")
    slowdown = _positive(slowdown, "slowdown")
    exaggerate = _positive(exaggerate, "exaggerate")
    dpi = _positive(dpi, "dpi")
    if width is not None:
        width = _positive(width, "width")
    if t_range is not None:
        try:
            t_range = (float(t_range[0]), float(t_range[1]))
        except (TypeError, ValueError, IndexError):
            raise ParameterError(f"t_range must be (start, end) in s, got {t_range!r}") from None
    if path is not None and Path(path).suffix.lower() not in (".gif", ".mp4"):
        raise ParameterError(f"animation file {str(path)!r}: the suffix must be .gif or .mp4")
    if path is not None and Path(path).suffix.lower() == ".mp4" and not ffmpeg_available():
        raise ParameterError("writing an MP4 needs ffmpeg, which is not installed; write a "
                             ".gif instead")
    responses, labels = _as_responses(result, labels, scenario)
    anim = Animation(responses, labels, fps=fps, slowdown=slowdown, t_range=t_range,
                     exaggerate=exaggerate, model=model, trace=trace, ghost=bool(ghost),
                     dpi=dpi, title=title, width=width)
    if path is None:
        return anim
    try:
        return anim.save(path, progress=progress)
    finally:
        anim.close()


def _positive(v, name):
    if isinstance(v, bool):
        raise ParameterError(f"{name} must be a positive number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise ParameterError(f"{name} must be a positive number, got {v!r}")
    return f
