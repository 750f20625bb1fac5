/* Playback in the browser (app/callbacks/playback.py registers these as clientside callbacks).

   The run's frames are already in the page (the sim-store playback payload: exact states
   x(k t_final / (F - 1)) on a uniform grid), so Play needs no server: each tick of the
   interval moves the slider to the frame that the wall clock says (the playback lasts its
   nominal duration whatever the tick rate), and the clock label, the trajectory cursor and
   the node colours follow the slider here too.

   A per-agent run (app/compute_distributed.playback_broadcasts) also brings the first
   broadcasts of its exact log, (agent, time): while the slider is past 0, an agent with a
   broadcast b in (t - Δt, t] wears a ring in its raster colour (thicker and more opaque the
   more recent), its out-links (to the agents that receive x̂_j) flash in that colour, and the
   event raster (#fig-int) gets the same cursor as the trajectories. The legend beside the
   playback says what the ring means and where the marking stops when the log was capped.

   Keyboard: ← / → (or [ / ]) step to the previous / next triggering instant (the server
   explains the instant: app/callbacks/playback.py). Nothing here is sent anywhere. */
window.dash_clientside = Object.assign({}, window.dash_clientside);
(function () {
  var NO = function () { return window.dash_clientside.no_update; };

  function clamp01(f) { f = Number(f) || 0; return f < 0 ? 0 : (f > 1 ? 1 : f); }

  /* x(t) at slider fraction f: the frame, linear between frames (as app/budget.state_at_fraction). */
  function stateAt(sim, f) {
    var fr = sim.frames, n = fr.length;
    var pos = clamp01(f) * (n - 1);
    var k = Math.min(Math.floor(pos), n - 2), w = pos - k;
    return fr[k].map(function (v, j) { return (1 - w) * v + w * fr[k + 1][j]; });
  }

  /* The colour of v on the scale [[stop, "rgb(r,g,b)"], ...] over [lo, hi], interpolated in RGB
     as plotly.colors.sample_colorscale does (app/drawing.state_colours). */
  function colourOf(scale, v, lo, hi) {
    var span = (hi - lo) || 1, f = clamp01((v - lo) / span);
    var i = 1;
    while (i < scale.length - 1 && scale[i][0] < f) { i++; }
    var a = scale[i - 1], b = scale[i];
    var w = b[0] > a[0] ? (f - a[0]) / (b[0] - a[0]) : 0;
    var ca = a[1].match(/[\d.]+/g).map(Number), cb = b[1].match(/[\d.]+/g).map(Number);
    var c = ca.map(function (x, j) { return Math.round(x + w * (cb[j] - x)); });
    return "rgb(" + c.join(", ") + ")";
  }

  function sel(label) { return "node[id = " + JSON.stringify(label) + "]"; }
  function outLinks(label) { return "edge[source = " + JSON.stringify(label) + "]"; }

  /* The sent broadcasts of a per-agent run (null for a centralised one). */
  function broadcastsOf(sim) {
    var bc = sim && sim.broadcasts;
    return (bc && bc.times && bc.agents && bc.times.length === bc.agents.length) ? bc : null;
  }

  /* Per agent (0-based), the age t - b of its latest sent broadcast b with t - Δt < b <= t.
     The log is in time order (consensus.distributed.engine): a binary search for the last b <= t,
     then back while b > t - Δt. */
  function recentBroadcasts(bc, t) {
    var times = bc.times, agents = bc.agents, lo = 0, hi = times.length, age = {};
    while (lo < hi) { var mid = (lo + hi) >> 1; if (times[mid] <= t) { lo = mid + 1; } else { hi = mid; } }
    for (var k = lo - 1; k >= 0 && times[k] > t - bc.window; k--) {
      if (!(agents[k] in age)) { age[agents[k]] = t - times[k]; }
    }
    return age;
  }

  /* The ring and the flashing out-links of each agent that broadcast in the last Δt:
     s = 1 - age / Δt in (0, 1] (1: broadcast now) sets the width and the opacity. */
  function broadcastStyles(bc, labels, t) {
    var age = recentBroadcasts(bc, t), out = [];
    Object.keys(age).forEach(function (a) {
      var lab = labels[a], col = bc.colours[a];
      if (lab === undefined || !col) { return; }
      var s = 1 - age[a] / bc.window;
      out.push({selector: sel(lab), style: {"border-width": 3 + 5 * s, "border-color": col,
                                            "border-opacity": 0.3 + 0.7 * s, "border-style": "solid"}});
      out.push({selector: outLinks(lab), style: {"line-color": col, "target-arrow-color": col,
                                                 "width": 2 + 3 * s, "opacity": 0.4 + 0.6 * s,
                                                 "z-index": 10}});
    });
    return out;
  }

  /* Draw (f > 0) or remove the red cursor at time t on the plot inside #id. */
  function drawCursor(id, f, t) {
    var el = document.querySelector("#" + id + " .js-plotly-plot");
    if (!(el && el.layout && window.Plotly)) { return; }
    var shapes = (el.layout.shapes || []).filter(function (s) { return s.name !== "play-cursor"; });
    if (f > 0) {
      shapes.push({type: "line", name: "play-cursor", xref: "x", x0: t, x1: t, yref: "paper",
                   y0: 0, y1: 1, line: {color: "#e63946", width: 1.5}});
    }
    window.Plotly.relayout(el, {shapes: shapes});
  }

  function g4(v) { return String(Number(Number(v).toPrecision(4))); }

  window.dash_clientside.etcPlay = {
    /* Play/pause and the ticks: [slider value, interval disabled, button text, clock]. */
    play: function (clicks, ticks, stopped, frac, clock, config) {
      var ctx = window.dash_clientside.callback_context;
      var trig = ctx && ctx.triggered && ctx.triggered.length ? ctx.triggered[0].prop_id : "";
      var frames = (config && config.steps) || 120, duration = (config && config.duration_ms) || 9600;
      var now = window.performance.now();
      if (trig.indexOf("play-btn") === 0) {
        if (stopped) {
          var f0 = clamp01(frac) >= 1 ? 0 : clamp01(frac);
          return [f0, false, "❚❚ Pause", {t0: now, f0: f0}];
        }
        return [NO(), true, "▶ Play", null];
      }
      if (!clock || stopped) { return [NO(), NO(), NO(), NO()]; }
      var f = clock.f0 + (now - clock.t0) / duration;
      if (f >= 1) { return [1, true, "▶ Play", null]; }
      return [Math.floor(f * frames + 1e-9) / frames, NO(), NO(), NO()];
    },

    /* The clock label; the red cursor on the trajectories is drawn with Plotly.relayout (no
       figure travels anywhere). Returns the label text. */
    cursor: function (frac, sim) {
      if (!sim || !sim.frames) { return NO(); }
      var f = clamp01(frac), t = f * sim.t_final;
      drawCursor("fig-traj", f, t);
      if (broadcastsOf(sim)) { drawCursor("fig-int", f, t); }   // the event raster
      return "t = " + t.toFixed(3);
    },

    /* The legend of the rings: [text, class]. Empty for a centralised run; when the log
       sent was capped, says how many broadcasts are marked and from which t on none is,
       and says so loudly once the slider is past it. */
    broadcastNote: function (frac, sim) {
      var bc = broadcastsOf(sim);
      if (!bc) { return ["", "play-bcast-note"]; }
      var text = "ring = broadcast in the last Δt = " + g4(bc.window) + " (" + bc.window_frames +
                 " frames; thicker = more recent), in the agent's raster colour; its out-links " +
                 "flash (the neighbours receive x̂_j)";
      var cls = "play-bcast-note";
      if (bc.capped_by) {
        var n = bc.times.length, last = n ? bc.times[n - 1] : 0;
        var why = bc.capped_by === "bytes" ? "the playback's byte budget" :
                  "the cap of " + bc.cap.toLocaleString("en") + " broadcasts";
        var stop = "marking stops after t = " + g4(last) + ": only the first " +
                   n.toLocaleString("en") + " of " + bc.total.toLocaleString("en") +
                   " broadcasts are marked (" + why + ")";
        var past = clamp01(frac) * sim.t_final > last;
        text = (past ? "⚠ " + stop + " · " : "") + text + (past ? "" : " · " + stop);
        cls += past ? " capped past" : " capped";
      }
      return [text, cls];
    },

    /* The drawing's stylesheet: the base sheet, the nodes coloured by x(t) while the slider is
       past 0 (the exact x(t_k) when an instant is being stepped through), the rings and
       flashing out-links of a per-agent run's recent broadcasts, and the pending edge source
       of the draw-edge tool. */
    colour: function (frac, colour, sim, pending, stepped, config) {
      var sheet = (config && config.base_sheet ? config.base_sheet : []).slice();
      var f = clamp01(frac);
      if (colour && colour.length && sim && sim.frames && f > 0) {
        var x = (stepped && stepped.x && Math.abs(stepped.frac - f) < 1e-12) ? stepped.x : stateAt(sim, f);
        sim.labels.forEach(function (lab, j) {
          sheet.push({selector: sel(lab), style: {
            "background-color": colourOf(config.scale, x[j], sim.lo, sim.hi),
            "label": lab + "\n" + x[j].toFixed(2), "text-wrap": "wrap", "font-size": "data(fs2)"}});
        });
      }
      var bc = broadcastsOf(sim);
      if (bc && f > 0) {
        sheet = sheet.concat(broadcastStyles(bc, sim.labels, f * sim.t_final));
      }
      if (pending) {
        sheet.push({selector: sel(pending), style: {"border-width": 6, "border-color": "#0072B2",
                                                    "border-style": "double"}});
      }
      return sheet;
    },

    /* A new run: the instant shown beside the playback belongs to the old one. */
    clearStep: function (sim) { return [null, null]; }
  };

  if (!window.__etcPlayKeys) {
    window.__etcPlayKeys = true;
    document.addEventListener("keydown", function (ev) {
      if (ev.ctrlKey || ev.metaKey || ev.altKey) { return; }
      var t = ev.target || {}, tag = (t.tagName || "").toLowerCase();
      if (tag === "input" || tag === "textarea" || tag === "select" || t.isContentEditable ||
          (t.getAttribute && t.getAttribute("role") === "slider")) { return; }
      var id = (ev.key === "ArrowRight" || ev.key === "]") ? "event-next" :
               (ev.key === "ArrowLeft" || ev.key === "[") ? "event-prev" : null;
      var btn = id && document.getElementById(id);
      if (btn && !btn.disabled) { ev.preventDefault(); btn.click(); }
    });
  }
})();
