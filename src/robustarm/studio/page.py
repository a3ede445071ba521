"""The studio page: Panel widgets on a :class:`~.session.Session`, Bokeh plots of its last valid design and run.

Every control is labelled by its scenario key (Bokeh renders the widget's name as a ``<label>`` of its input) and
shows its admissible range beside it; an edit the session refuses shows its message there and in the status line
and leaves the last valid design on screen, marked as such. Nothing here computes a design: the session does.
"""

from __future__ import annotations

import html
import json

import numpy as np
import panel as pn
from bokeh.models import BoxAnnotation, ColumnDataSource, HoverTool, Span
from bokeh.palettes import Category10_10
from bokeh.plotting import figure

from ..limits import TOML_BYTES, MIB
from ..pipeline.arm import ScenarioRun
from .jobs import DEFAULT_BUDGET, Finished, Job
from .session import Control, Outcome, Session, parse_value

COLOURS = Category10_10
PLOT = dict(height=260, sizing_mode="stretch_width", toolbar_location="above",
            tools="pan,wheel_zoom,box_zoom,reset,save")


def _fmt(value: float, digits: int = 6) -> str:
    return f"{value:.{digits}g}"


def _table(header, rows, status=None) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = ""
    for i, row in enumerate(rows):
        style = "" if status is None else (' style="background:#e6f4ea"' if status[i] else
                                           ' style="background:#fce8e6"')
        body += f"<tr{style}>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
    return f'<table class="ra-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def gain_html(run: ScenarioRun) -> str:
    """K = [K_p  K_v] as two tables, 6 significant figures."""
    K = run.design.K
    n = K.shape[0]
    parts = []
    for name, block in (("position gains K_p", K[:, :n]), ("velocity gains K_v", K[:, n:])):
        rows = [[f"joint {i + 1}"] + [_fmt(v) for v in block[i]] for i in range(n)]
        parts.append(f"<b>{name}</b>" + _table([""] + [f"q{j + 1}" for j in range(n)], rows))
    return '<div id="ra-gain">' + "".join(parts) + "</div>"


def certificate_html(run: ScenarioRun) -> str:
    d = run.design
    c = d.certificate
    rows = [("(4.15) epsilon1 < (1 - delta_f)/delta_e", _fmt(d.epsilon1), _fmt(c.epsilon1_margin), c.holds_4_15),
            ("(4.15)-(4.16) epsilon2 bound", _fmt(d.epsilon2), _fmt(c.epsilon2_margin), c.holds_4_15),
            ("(4.16) relative Riccati residual", _fmt(c.riccati_residual, 3), "", True),
            ("(4.19) r >= 0.5", _fmt(d.r), _fmt(c.r_margin), c.r_margin >= 0),
            ("(4.19) smallest certifiable alpha2", _fmt(c.alpha2_min), _fmt(c.alpha2_margin), c.holds_4_19),
            ("(4.12) nominal poles in the strip", str(c.poles_in_strip), _fmt(c.strip_margin), c.poles_in_strip),
            ("(4.13) nominal ||T_xw||inf <= delta", _fmt(c.hinf_norm), _fmt(c.hinf_margin), c.hinf_within_bound)]
    verdict = "holds" if c.holds else "does NOT hold"
    return (f'<div id="ra-certificate"><b>certificate {verdict}</b>'
            + _table(("condition", "value", "margin", "holds"), [r[:3] + ("yes" if r[3] else "no",) for r in rows],
                     [bool(r[3]) for r in rows]) + "</div>")


def _error(text: str) -> str:
    return f'<span class="ra-error" style="color:#b3261e">{text}</span>'


class Studio:
    """The page of one session; :attr:`layout` is what is served.

    Every computation (an edit's design and run, an upload, the pole cloud, the margin) runs in a child process
    (:class:`~.jobs.Job`) within ``budget`` seconds; the status says "computing..." meanwhile, and the next
    computation of the page, or closing it, cancels the one before.
    """

    def __init__(self, session: Session, budget: float = DEFAULT_BUDGET):
        self.session = session
        self.budget = float(budget)
        self.job: Job | None = None
        self.document = pn.state.curdoc   # None outside a server: outcomes are then applied in the worker
        if self.document is not None and pn.state.curdoc.session_context is not None:
            pn.state.on_session_destroyed(lambda context: self.cancel())
        self.status = pn.pane.Markdown("", sizing_mode="stretch_width", css_classes=["ra-status"])
        self.notes: dict[Control, pn.pane.Markdown] = {}
        self.widgets: dict[Control, pn.widgets.Widget] = {}
        self.cloud = None
        self.upload = pn.widgets.FileInput(accept=".toml", name=f"upload a scenario (.toml, at most "
                                                                f"{TOML_BYTES // MIB} MiB)")
        self.upload.param.watch(self._uploaded, "value")
        self.download_toml = pn.widgets.FileDownload(callback=self._toml_file, filename="scenario.toml",
                                                     label="download scenario.toml", button_type="primary")
        self.download_json = pn.widgets.FileDownload(callback=self._json_file, filename="results.json",
                                                     label="download results.json")
        self.body = pn.Column(sizing_mode="stretch_width")
        self.layout = pn.Column(
            pn.pane.Markdown("# robustarm studio", margin=(0, 10)),
            pn.Row(self.upload, self.download_toml, self.download_json),
            self.status, self.body, sizing_mode="stretch_width")
        self._build()

    # --- building ---------------------------------------------------------------------------------

    def _build(self) -> None:
        session = self.session
        self.notes.clear()
        self.widgets.clear()
        groups = []
        for group, controls in session.controls().items():
            items = []
            for control in controls:
                widget = self._widget(control)
                note = pn.pane.Markdown(self._note_text(control), css_classes=["ra-note"], margin=(0, 10, 8, 10),
                                        styles={"font-size": "12px", "color": "#555"})
                self.widgets[control], self.notes[control] = widget, note
                items += [widget, note]
            groups.append(pn.Card(*items, title=f"[{controls[0].table}]" if controls else group,
                                  sizing_mode="stretch_width", collapsed=group not in ("design", "controller")))
        self.results = pn.Column(sizing_mode="stretch_width")
        self.body.objects = [pn.Row(pn.Column(*groups, width=340), self.results, sizing_mode="stretch_width")]
        self.status.object = f"**{html.escape(session.source)}**: {session.kind} scenario. " + (
            f"designed and simulated in {1e3 * session.results.seconds:.0f} ms" if session.results else "")
        self._draw()

    def _widget(self, control: Control):
        value = self.session.value(control)
        name = control.label
        choices = self.session.choices(control)
        if choices:
            widget = pn.widgets.Select(name=name, options=list(choices), value=value if value in choices else
                                       choices[0], sizing_mode="stretch_width")
            widget.param.watch(lambda event, c=control: self._edited(c, event.new), "value")
            return widget
        if isinstance(value, (int, float)) and not isinstance(value, bool) or value is None and \
                control.key not in ("tuning", "anti_windup", "Q"):
            placeholder = "" if self.session.chosen(control) is None else f"rule: {self.session.chosen(control):.6g}"
            widget = pn.widgets.FloatInput(name=name, value=None if value is None else float(value),
                                           placeholder=placeholder or "(none)", sizing_mode="stretch_width")
        else:
            widget = pn.widgets.TextInput(name=name, value="" if value is None else json.dumps(value).strip('"'),
                                          sizing_mode="stretch_width")
        widget.param.watch(lambda event, c=control: self._edited(c, event.new), "value")
        return widget

    def _note_text(self, control: Control, error: str = "") -> str:
        text = self.session.admissible(control)
        if error:
            return f'<span class="ra-error" style="color:#b3261e">{html.escape(error)}</span>'
        return html.escape(text)

    # --- computing off the event loop ----------------------------------------------------------------

    def cancel(self) -> None:
        """The page's computation, if any, is no longer wanted (the page closed, or another one starts)."""
        if self.job is not None:
            self.job.cancel()
            self.job = None

    def _compute(self, what: str, work, done) -> None:
        """``work()`` in a worker within the budget; ``done(Finished)`` on the page once it ends (if still wanted)."""
        self.cancel()
        self._what = f"computing... ({html.escape(what)}; at most {self.budget:g} s)"
        self.status.object = self._what
        self.job = Job(work, done, self._deliver, self.budget, report=self._progress)

    def _progress(self, line: str) -> None:
        """A progress line of the computation (the bounds' cells, a path's IK), under its "computing..."."""
        self.status.object = f"{self._what}: {html.escape(line)}"

    def _deliver(self, callback) -> None:
        document = self.document
        if document is None:
            callback()
            return
        from panel.io.state import set_curdoc

        def run():
            with set_curdoc(document):
                callback()

        document.add_next_tick_callback(run)

    def _trouble(self, finished: Finished) -> str | None:
        """The status text of a computation that gave no value (stopped or failed), else None."""
        if finished.stopped:
            return (f"{finished.stopped}: raise the budget (robustarm studio --budget SECONDS) or ask for less "
                    "(a smaller [uncertainty] max_cells, a shorter t_final)")
        if finished.error:
            return f"internal error: {finished.error}"
        return None

    # --- events -----------------------------------------------------------------------------------

    def _edited(self, control: Control, value) -> None:
        if isinstance(value, str) and not self.session.choices(control):
            value = parse_value(value)
        candidate = self.session.copy()
        self._compute(f"[{control.table}] {control.key}", lambda: (candidate, candidate.set(control, value)),
                      lambda finished: self._edit_done(control, finished))

    def _edit_done(self, control: Control, finished: Finished) -> None:
        trouble = self._trouble(finished)
        if trouble is not None:
            outcome = Outcome(False, trouble, control)
        else:
            candidate, outcome = finished.value
            if outcome.ok:
                self.session = candidate
        for other, note in self.notes.items():
            note.object = self._note_text(other, outcome.message if (not outcome.ok and other == control) else "")
        if outcome.ok:
            self.status.object = f"**{html.escape(self.session.source)}**: {html.escape(outcome.message)}"
            self._draw()
        elif outcome.message:
            self.status.object = (_error(f"**not applied** — {html.escape(outcome.message)}")
                                  + "; the plots show the last valid design")

    def _uploaded(self, event) -> None:
        if not event.new:
            return
        name = self.upload.filename or "upload.toml"
        data = event.new

        def work():
            try:
                return Session.from_text(data.decode("utf-8"), name)
            except (UnicodeDecodeError, ValueError) as exc:   # bad input: its message (a str crosses back)
                return str(exc)

        self._compute(f"the upload {name}", work, self._upload_done)

    def _upload_done(self, finished: Finished) -> None:
        trouble = self._trouble(finished)
        if trouble is None and not isinstance(finished.value, Session):
            trouble = str(finished.value)
        if trouble is not None:
            self.status.object = _error(f"**upload refused** — {html.escape(trouble)}")
            return
        self.session = finished.value
        self._build()

    def _toml_file(self):
        import io
        return io.BytesIO(self.session.to_toml().encode("utf-8"))

    def _json_file(self):
        import io
        return io.BytesIO(self.session.results_json().encode("utf-8"))

    # --- drawing ----------------------------------------------------------------------------------

    def _draw(self) -> None:
        """The last valid design and run; a failure to draw says so and leaves what was on screen."""
        run = self.session.results.run
        try:
            objects = self._arm_results(run) if isinstance(run, ScenarioRun) else self._joint_results(run)
        except Exception as exc:   # never a broken page: the status says what failed
            self.status.object = (f'<span class="ra-error" style="color:#b3261e">**could not draw the results** — '
                                  f"{html.escape(type(exc).__name__)}: {html.escape(str(exc))}</span>")
            return
        self.results.objects = objects

    def _arm_results(self, run: ScenarioRun) -> list:
        result = run.result
        items = [pn.pane.HTML(gain_html(run), sizing_mode="stretch_width"),
                 pn.pane.HTML(certificate_html(run), sizing_mode="stretch_width"),
                 self._poles(run)]
        cloud = pn.widgets.Button(name="adversarial pole cloud", button_type="default")
        cloud.on_click(lambda event: self._pole_cloud(run))
        margin = pn.widgets.Button(name="guaranteed margin", button_type="default")
        self.margin_text = pn.pane.Markdown("", css_classes=["ra-margin"])
        margin.on_click(lambda event: self._margin(run))
        items += [pn.Row(cloud, margin), self.margin_text]
        t = result.t
        items.append(self._lines("tracking error q_ref - q (rad)", t, result.q_ref - result.q, "e"))
        items.append(self._lines("applied torque (N m)", t, result.tau, "tau"))
        if result.voltage is not None:
            items.append(self._lines("armature voltage (V)", t, result.voltage, "V"))
            items.append(self._lines("armature current (A)", t, result.current, "i"))
        bounds = self.session.results.scenario.bounds
        if bounds is not None:
            rows = [(name, _fmt(getattr(bounds, name).upper), getattr(bounds, name).method,
                     _fmt(getattr(bounds, name).lower)) for name in ("delta_f", "delta_e", "delta_w")]
            items.append(pn.pane.HTML("<b>bounds from [uncertainty]</b>" + _table(
                ("bound", "sound upper", "method", "searched lower"), rows), sizing_mode="stretch_width"))
        items.append(self._animation(run))
        m = run.metrics
        items.insert(0, pn.pane.Markdown(
            f"max |e| after {m.settle_time:g} s: {', '.join(f'{v:.3e}' for v in m.max_error_after_settle)} rad; "
            f"peak |tau|: {', '.join(f'{v:.4g}' for v in m.peak_torque)} N m"
            + ("" if not m.peak_voltage else f"; peak |V|: {', '.join(f'{v:.4g}' for v in m.peak_voltage)} V"),
            css_classes=["ra-metrics"]))
        return items

    def _joint_results(self, run) -> list:
        """A PID's rule, Ku, Tu and gains, or a state feedback's K, poles and their sensitivity; the step response."""
        result = run.result
        rows = [(k, _fmt(v) if isinstance(v, float) else str(v)) for k, v in run.summary().items()
                if isinstance(v, (int, float, str))]
        design = run.design
        if hasattr(design, "gains"):   # PID
            u = design.ultimate
            head = [("tuning rule", self.session.value(Control("controller", "tuning")))] + (
                [] if u is None else [("Ku (V/rad)", _fmt(u.Ku)), ("Tu (s)", _fmt(u.Tu))]) + [
                (k, _fmt(v) if isinstance(v, float) else str(v)) for k, v in _design_rows(design.gains)] + [
                ("anti-windup", design.controller.anti_windup),
                ("output limit", "none" if design.controller.output_limit is None else
                 _fmt(design.controller.output_limit))]
        else:
            head = [("K", ", ".join(_fmt(v) for v in np.ravel(design.K))),
                    ("requested poles", ", ".join(_fmt(complex(p).real) + (f"{complex(p).imag:+.4g}j" if
                                                                          complex(p).imag else "")
                                                  for p in design.poles)),
                    ("achieved poles", ", ".join(f"{complex(p).real:.6g}" + (f"{complex(p).imag:+.4g}j" if
                                                                             complex(p).imag else "")
                                                 for p in design.closed_loop_poles)),
                    ("pole condition numbers", ", ".join(_fmt(v, 4) for v in design.pole_condition)),
                    ("eigenvector condition", _fmt(design.eigenvector_condition, 4)),
                    ("method", design.method)]
            head += [(f"K rounded to {d} significant figures: largest Re(pole)", _fmt(v, 4) + (" (unstable)" if v >= 0
                                                                                            else ""))
                     for d, v in self.session.rounding()]
        text = pn.pane.HTML('<div id="ra-joint-design"><b>design</b>' + _table(("", ""), head)
                            + "<b>response</b>" + _table(("", ""), rows) + "</div>", sizing_mode="stretch_width")
        return [text, self._lines("output y (rad)", result.t, np.asarray(result.y).reshape(len(result.t), -1), "y"),
                self._lines("control u (V)", result.t, np.asarray(result.u).reshape(len(result.t), -1), "u")]

    def _poles(self, run: ScenarioRun):
        spec = run.design.spec
        poles = run.design.closed_loop_poles
        fig = figure(title="closed-loop poles and the strip -alpha2 < Re s < -alpha1", x_axis_label="Re s",
                     y_axis_label="Im s", **PLOT)
        fig.add_layout(BoxAnnotation(left=-spec.alpha2, right=-spec.alpha1, fill_color="#2b8a3e", fill_alpha=0.12))
        fig.add_layout(Span(location=-run.design.certificate.alpha2_min, dimension="height", line_dash="dotted",
                            line_color="#c4451c"))
        source = ColumnDataSource({"re": poles.real, "im": poles.imag})
        fig.scatter("re", "im", source=source, marker="x", size=12, line_width=2, color="#1f5fa8",
                    legend_label="poles of A - BK")
        fig.add_tools(HoverTool(tooltips=[("Re", "@re{0.0000}"), ("Im", "@im{0.0000}")]))
        self.cloud_source = ColumnDataSource({"re": [], "im": []})
        fig.scatter("re", "im", source=self.cloud_source, size=3, alpha=0.4, color="#999999",
                    legend_label="adversarial cloud")
        fig.legend.location = "top_left"
        return pn.pane.Bokeh(fig, sizing_mode="stretch_width")

    def _pole_cloud(self, run: ScenarioRun) -> None:
        """300 sampled plants of the design's family and the adversarial search: their poles on the map."""
        from ..analysis.verification import verify_design

        self._compute("sampling the perturbation family and searching for the worst plant",
                      lambda: verify_design(run.design, samples=300, adversarial=True), self._cloud_done)

    def _cloud_done(self, finished: Finished) -> None:
        trouble = self._trouble(finished)
        if trouble is not None:
            self.status.object = _error(html.escape(trouble))
            return
        poles = np.ravel(finished.value.poles)
        self.cloud_source.data = {"re": poles.real, "im": poles.imag}
        self.status.object = html.escape(finished.value.verdict)

    def _margin(self, run: ScenarioRun) -> None:
        """How far the bounds may grow: the certified lower and the adversarial upper bound (analysis.margin)."""
        from ..analysis.margin import guaranteed_margin

        self.margin_text.object = "bracketing the guaranteed margin..."
        self._compute("bracketing the guaranteed margin", lambda: guaranteed_margin(run.design), self._margin_done)

    def _margin_done(self, finished: Finished) -> None:
        trouble = self._trouble(finished)
        if trouble is not None:
            self.margin_text.object = html.escape(trouble)
            return
        margin = finished.value
        self.status.object = "the guaranteed margin, bracketed"
        self.margin_text.object = html.escape(margin.verdict) if hasattr(margin, "verdict") else (
            f"certified up to k = {margin.lower:.4g}, broken above k = {margin.upper:.4g}")

    def _lines(self, title: str, t, values, name: str):
        fig = figure(title=title, x_axis_label="t (s)", **PLOT)
        values = np.asarray(values)
        for j in range(values.shape[1]):
            fig.line(t, values[:, j], color=COLOURS[j % len(COLOURS)], legend_label=f"{name}{j + 1}", line_width=1.5)
        fig.add_tools(HoverTool(tooltips=[("t", "$x{0.000}"), (name, "$y{0.0000e}")]))
        fig.legend.click_policy = "hide"
        return pn.pane.Bokeh(fig, sizing_mode="stretch_width")

    def _animation(self, run: ScenarioRun):
        """The arm's links through the run (a side view of a 3-D arm), one frame per output sample, on a player."""
        scenario = self.session.results.scenario
        model = scenario.nominal
        q = run.result.q
        frames = np.array([model.link_frames(qk)[:, :3, 3] for qk in q[:: max(1, len(q) // 200)]])
        planar = np.allclose(frames[..., 2], frames[0, 0, 2])
        x, y = frames[..., 0], (frames[..., 1] if planar else frames[..., 2])
        fig = figure(title="the arm" + ("" if planar else " (side view, x-z)"), match_aspect=True,
                     height=320, sizing_mode="stretch_width", tools="pan,wheel_zoom,reset")
        source = ColumnDataSource({"x": x[0], "y": y[0]})
        fig.line("x", "y", source=source, line_width=4, color="#1f5fa8")
        fig.scatter("x", "y", source=source, size=8, color="#c4451c")
        fig.line(x[:, -1], y[:, -1], color="#999999", line_dash="dashed")
        player = pn.widgets.Player(name="frame", start=0, end=len(frames) - 1, value=0, interval=50, loop_policy="loop",
                                   sizing_mode="stretch_width")
        player.param.watch(lambda event: source.data.update({"x": x[event.new], "y": y[event.new]}), "value")
        return pn.Column(pn.pane.Bokeh(fig, sizing_mode="stretch_width"), player, sizing_mode="stretch_width")


def _design_rows(design) -> list[tuple[str, object]]:
    fields = getattr(design, "__dataclass_fields__", {})
    rows = []
    for name in fields:
        value = getattr(design, name)
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            rows.append((name, value))
        elif hasattr(value, "__dataclass_fields__"):
            for sub in value.__dataclass_fields__:
                v = getattr(value, sub)
                if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                    rows.append((f"{name}.{sub}", v))
    return rows


def studio_page(session: Session, budget: float = DEFAULT_BUDGET) -> pn.viewable.Viewable:
    """The page of ``session`` (one per browser tab; its computations within ``budget`` seconds each)."""
    pn.extension(disconnect_notification="The connection to the studio was lost (the server stopped, or an "
                                         f"upload was over {TOML_BYTES // MIB} MiB): reload the page.")
    return Studio(session, budget).layout
