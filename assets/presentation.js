/* Presentation mode, entirely in the browser (app/callbacks/presentation.py).
   The page root gets the class "presenting" (CSS: larger type, editor and diagnostics
   hidden) and every plotly figure gets larger fonts. A figure the server sends later is
   enlarged after it is drawn (plotly_afterplot), so the mode survives new runs. */
window.dash_clientside = Object.assign({}, window.dash_clientside);
(function () {
  /* the back row (issue 17, trap 7): titles >= 22 px, ticks and legends >= 18 px */
  var BIG = {"font.size": 18, "legend.font.size": 18, "title.font.size": 22};
  var NORMAL = {"font.size": null, "legend.font.size": null, "title.font.size": null};
  /* At 18 px a legend beside the plot took half a States plot's width (the 40-agent ring's
     band entries) and one inside the axes covered V(t)'s start: presenting, every legend
     lies below its plot, horizontal, at the figure's bottom edge (plotly makes room for
     it), across the figure's whole width (a row holds three of the States plot's entries
     where the plot area's width held two); the figure's own placement comes back on
     leaving. */
  var BELOW = {"legend.orientation": "h", "legend.xref": "container", "legend.x": 0,
               "legend.xanchor": "left", "legend.yref": "container", "legend.y": 0,
               "legend.yanchor": "bottom"};
  var PLACE = ["orientation", "xref", "x", "xanchor", "yref", "y", "yanchor"];
  /* V(t)'s plot area was 53-59 % of its figure's width presenting: beside 18 px tick labels
     ("5·10⁻²") its rotated axis title took another 30 px of a 288 px figure. Presenting,
     the title above the plot ("Lyapunov V(t)", "Disagreement ‖x − c1‖") names the axis and
     the axis title goes; it comes back on leaving. */
  var NO_YTITLE = {"yaxis.title.text": null};   /* "" would keep its room: null removes it */

  /* A crowded run's States note ("40 agents: band per SCC; pick agents in the chooser",
     left at the plot area's edge) was cut at the figure's right edge: presenting, it ends
     at the plot area's right edge (the room on the left is the axis's margin). */
  function agentsNote(el) {
    var out = {};
    if (!el.closest("#fig-traj")) { return out; }
    (el.layout.annotations || []).forEach(function (a, i) {
      if (a.name === "agents") { out["annotations[" + i + "].x"] = 1; out["annotations[" + i + "].xanchor"] = "right"; }
    });
    return out;
  }

  function untitledY(el) { return !!el.closest("#fig-lyap"); }

  /* V(t) without a label at its right edge (the per-agent disagreement plot's "T1" sits
     there): a 10 px right margin instead of 20 (plotly widens it for a tick label). */
  function narrowRight(el) {
    return untitledY(el) && !(el.layout.annotations || []).length ? {"margin.r": 10} : {};
  }
  /* The Sweep tab's figure is taller than what is left of a 768 px screen under its form:
     its legend, at the bottom, was below the fold. Presenting, it sits at the top, under
     the title and above the panel titles (the top margin grows by its measured height). */
  var TITLE_PX = 44, PANEL_PX = 40;

  function presenting() {
    var page = document.getElementById("page");
    return !!(page && page.classList.contains("presenting"));
  }

  function atTop(el) { return !!el.closest("#fig-sweep"); }

  /* The figure's own values of ``keys`` (null where unset: plotly's default comes back). */
  function own(el, keys) {
    var out = {};
    keys.forEach(function (k) {
      var v = k.split(".").reduce(function (o, p) { return o == null ? undefined : o[p]; }, el.layout);
      out[k] = v === undefined ? null : v;
    });
    return out;
  }

  /* The Sweep figure's annotations in big type: panel titles (make_subplots': above the plots, anchored at
     their bottom) 22 px, any other with a smaller size of its own 18 px. The Compare
     figure's panel titles are 18 px: three panels share its width, "Theorem 5, γ = 0.9"
     at 22 px was wider than its panel. */
  function bigAnnotations(el, panelPx) {
    var out = {};
    (el.layout.annotations || []).forEach(function (a, i) {
      /* the Compare figure's note on its point budget ("39,072 markers: first 20 marked;
         ...", app/limits/response_budget.py) sits at a fraction of the panels' height below
         them: in a figure fitted to the screen it overprinted the time axes' titles, and at
         18 px it was cut; it is not for the back row: hidden while presenting */
      if (panelPx && a.name === "thinned") { out["annotations[" + i + "].visible"] = false; return; }
      var size = a.font && a.font.size;
      var panel = a.yref === "paper" && a.yanchor === "bottom" && !a.showarrow &&
                  (a.y >= 0.99 || !!panelPx);     /* the Compare grid's lower rows too */
      if (panel) { out["annotations[" + i + "].font.size"] = panelPx || 22; }
      else if (size && size < 18) { out["annotations[" + i + "].font.size"] = 18; }
    });
    return out;
  }

  function topLegend(el) {
    var H = (el._fullLayout && el._fullLayout.height) || 380;
    var bg = el.querySelector(".legend .bg");
    var h = bg ? bg.getBoundingClientRect().height : 30;
    return {"legend.orientation": "h", "legend.xref": "paper", "legend.x": 0,
            "legend.xanchor": "left", "legend.yref": "container", "legend.y": 1 - TITLE_PX / H,
            "legend.yanchor": "top", "title.yref": "container", "title.y": 1 - 8 / H,
            "title.yanchor": "top", "margin.t": Math.ceil(TITLE_PX + h + PANEL_PX), "margin.b": 80};
  }

  function apply(el) {
    if (!el || !el.layout || !window.Plotly) { return; }
    var on = presenting();
    var size = el.layout.font && el.layout.font.size;
    if (on && size !== BIG["font.size"]) {
      var keys = PLACE.map(function (k) { return "legend." + k; });
      if (atTop(el)) { keys = keys.concat(["title.yref", "title.y", "title.yanchor", "margin.t", "margin.b"]); }
      if (untitledY(el)) { keys = keys.concat(Object.keys(NO_YTITLE), Object.keys(narrowRight(el))); }
      var back = own(el, keys);
      (el.layout.annotations || []).forEach(function (a, i) {
        back["annotations[" + i + "].font.size"] = (a.font && a.font.size) || null;
        if (a.name === "thinned") { back["annotations[" + i + "].visible"] = a.visible === undefined ? null : a.visible; }
      });
      (el.layout.annotations || []).forEach(function (a, i) {
        if (("annotations[" + i + "].x") in agentsNote(el)) {
          back["annotations[" + i + "].x"] = a.x === undefined ? null : a.x;
          back["annotations[" + i + "].xanchor"] = a.xanchor || null;
        }
      });
      el.__etcBack = back;
      el.__etcOwnHeight = el.layout.height;     /* a new figure: its own height */
      var ch = compareHeight(el);
      if (ch) { back.height = el.layout.height; }
      var cmpFig = !!el.closest("#fig-compare");
      window.Plotly.relayout(el, Object.assign({}, BIG, atTop(el) ? topLegend(el) : BELOW,
                                               atTop(el) ? bigAnnotations(el) : {},
                                               cmpFig ? bigAnnotations(el, 18) : {},
                                               ch ? {height: ch} : {},
                                               untitledY(el) ? NO_YTITLE : {}, narrowRight(el),
                                               agentsNote(el)));
      return;
    }
    if (on) {                        /* the room left changed (a message, the viewport) */
      var h = compareHeight(el);
      if (h && Math.abs((el.layout.height || 0) - h) > 2) {
        if (el.__etcBack && !("height" in el.__etcBack)) { el.__etcBack.height = el.__etcOwnHeight; }
        window.Plotly.relayout(el, {height: h});
      }
    }
    if (on && atTop(el)) {          /* the legend's height at 18 px, once it is drawn, and */
      var want = topLegend(el), t = el.layout.margin && el.layout.margin.t;   /* the figure's */
      var ly = el.layout.legend && el.layout.legend.y;   /* height (--sweep-h): its place */
      if (Math.abs((t || 0) - want["margin.t"]) > 2 || Math.abs((ly || 0) - want["legend.y"]) > 0.002) {
        window.Plotly.relayout(el, want);
      }
    }
    if (!on && size === BIG["font.size"]) {
      window.Plotly.relayout(el, Object.assign({}, NORMAL, el.__etcBack || {}));
    }
  }

  /* The drawing: fitted to its canvas, node labels and weights >= 18 px on screen
     (font-size x zoom; the stylesheet's 15 / 12 px at zoom 0.6 were 9-10 px) where the
     room between the agents allows it. A crowded drawing (nodes shrunk below 38 px by
     app/editor/elements.py: a 40-agent ring's are about 15 px, its centres 20 px apart on
     the circle) cannot hold 18 px labels inside its nodes: presenting, its labels go
     outside the nodes, away from the drawing's centre, at 18 px, and only every s-th of
     them (s the smallest of 1, 2, 5, 10, 20, 50 whose labels meet no other label, no node
     and stay in the canvas; a 40-ring gets 2, 4, ..., 40); the others show while the
     pointer is on their node. The two links of a pair (i -> j and j -> i) bow apart by
     CURVE labels' heights (cytoscape's control-point-step-size), so that their 18 px weights
     do not sit on each other (they did on Examples 1 and 2). The stylesheet the server
     sends (playback colours) replaces these rules: re-applied. */
  var LABEL_PX = 18, NODE_PX = 44, CURVE = 2.2, CROWDED = 38, STRIDES = [1, 2, 5, 10, 20, 50];
  var BASE = {node: {"font-size": "data(fs)", width: "data(size)", height: "data(size)"},
              edge: {"font-size": "data(efs)", "control-point-step-size": 60}};
  var OUTSIDE = "label text-opacity font-size font-family text-margin-x text-margin-y min-zoomed-font-size " +
                "text-background-color text-background-opacity text-background-padding z-index";

  function cyOf() {
    var c = document.getElementById("cyto");
    var reg = c && (c._cyreg || (c.firstElementChild && c.firstElementChild._cyreg));
    return reg && reg.cy;
  }

  function overlaps(a, b) { return a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]; }

  /* Where each crowded node's label goes (screen px) and which are drawn. */
  function placeLabels(cy, px) {
    var W = cy.width(), H = cy.height(), nodes = cy.nodes();
    var ps = nodes.map(function (n) { return n.renderedPosition(); });
    var cx = 0, cyy = 0;
    ps.forEach(function (p) { cx += p.x; cyy += p.y; });
    cx /= ps.length; cyy /= ps.length;
    var font = "600 " + px + "px " + (getComputedStyle(cy.container()).fontFamily || "sans-serif");
    var circles = nodes.map(function (n, i) {
      var r = n.renderedOuterWidth() / 2;
      return [ps[i].x - r, ps[i].y - r, ps[i].x + r, ps[i].y + r];
    });
    var spots = nodes.map(function (n, i) {
      var dx = ps[i].x - cx, dy = ps[i].y - cyy, len = Math.sqrt(dx * dx + dy * dy);
      var ux = len > 1e-6 ? dx / len : 0, uy = len > 1e-6 ? dy / len : -1;
      var w = textPx(String(n.data("label")), font) + 2, h = px * 1.05;
      var d = n.renderedOuterWidth() / 2 + 3 + (Math.abs(ux) * w + Math.abs(uy) * h) / 2;
      var x = ps[i].x + ux * d, y = ps[i].y + uy * d;
      return {dx: ux * d, dy: uy * d, box: [x - w / 2, y - h / 2, x + w / 2, y + h / 2]};
    });
    function fits(i, kept) {
      var b = spots[i].box;
      if (b[0] < 1 || b[1] < 1 || b[2] > W - 1 || b[3] > H - 1) { return false; }
      for (var j = 0; j < circles.length; j++) { if (overlaps(b, circles[j])) { return false; } }
      return kept.every(function (k) { return !overlaps(b, spots[k].box); });
    }
    var best = [];
    for (var s = 0; s < STRIDES.length; s++) {
      var want = [], kept = [];
      for (var i = 0; i < spots.length; i++) { if ((i + 1) % STRIDES[s] === 0) { want.push(i); } }
      want.forEach(function (i) { if (fits(i, kept)) { kept.push(i); } });
      if (kept.length > best.length) { best = kept; }
      if (want.length && kept.length === want.length) { best = kept; break; }
    }
    return {spots: spots, shown: best};
  }

  function labelsOutside(cy, z) {
    var px = Math.ceil(10 * (LABEL_PX + 0.5)) / 10;
    var nodes = cy.nodes().removeStyle(OUTSIDE);
    var bb = nodes.boundingBox({includeLabels: false, includeOverlays: false});
    var font = "600 " + px + "px " + (getComputedStyle(cy.container()).fontFamily || "sans-serif");
    var widest = Math.max.apply(null, nodes.map(function (n) { return textPx(String(n.data("label")), font); }));
    var pad = Math.ceil(Math.max(widest, px * 1.05)) + 10;   /* the labels' ring round the nodes */
    var W = cy.width(), H = cy.height();
    z = Math.min((W - 2 * pad) / Math.max(bb.w, 1), (H - 2 * pad) / Math.max(bb.h, 1), 3);
    cy.zoom(z);
    cy.pan({x: W / 2 - z * (bb.x1 + bb.w / 2), y: H / 2 - z * (bb.y1 + bb.h / 2)});
    var got = placeLabels(cy, px), on = {};
    got.shown.forEach(function (i) { on[i] = true; });
    /* a hidden label is transparent and on its node (cytoscape takes a label of "" as "no
       bypass": the stylesheet's would come back), its place kept for the pointer */
    nodes.forEach(function (n, i) {
      var sp = got.spots[i], m = {"text-margin-x": sp.dx / z, "text-margin-y": sp.dy / z};
      n.scratch("_etcLabel", !!on[i]);
      n.scratch("_etcMargin", m);
      n.style(Object.assign({"font-size": px / z, "min-zoomed-font-size": 0, "z-index": 10},
                            {label: String(n.data("label")), "text-opacity": on[i] ? 1 : 0},
                            on[i] ? m : {"text-margin-x": 0, "text-margin-y": 0}));
    });
    return {shown: got.shown.length, z: z};
  }

  function hoverLabels(cy) {
    if (cy.__etcHover) { return; }
    cy.__etcHover = true;
    cy.on("mouseover", "node", function (ev) {
      var n = ev.target;
      if (!cy.__etcCrowded || n.scratch("_etcLabel")) { return; }
      n.style(Object.assign({"text-opacity": 1, "text-background-color": "#ffffff",
                             "text-background-opacity": 0.92, "text-background-padding": 2,
                             "z-index": 20}, n.scratch("_etcMargin") || {}));
    });
    cy.on("mouseout", "node", function (ev) {
      var n = ev.target;
      if (!cy.__etcCrowded || n.scratch("_etcLabel")) { return; }
      n.style({"text-opacity": 0, "text-background-opacity": 0, "z-index": 10, "text-margin-x": 0,
               "text-margin-y": 0});
    });
  }

  function signature(cy) {
    var ns = cy.nodes();
    return [ns.length, ns.length && ns[0].id(), ns.length && ns[ns.length - 1].id(), cy.width(),
            cy.height(), cy.zoom().toFixed(4), cy.pan().x.toFixed(1), cy.pan().y.toFixed(1),
            ns.length && ns[0].style("text-margin-x")].join("|");
  }

  function sizeDrawing(force) {
    var cy = cyOf();
    if (!cy || !cy.nodes().length) { return; }
    var on = presenting();
    if (!on) {
      if (cy.__etcBig) {
        cy.__etcBig = false;
        if (cy.__etcCrowded) { cy.nodes().removeStyle(OUTSIDE); cy.__etcCrowded = false; }
        cy.__etcSig = null;
        cy.style().selector("node").style(BASE.node).selector("edge").style(BASE.edge).update();
      }
      return;
    }
    var n = cy.nodes()[0];
    var room = parseFloat(n.data("size")) || CROWDED;
    if (room < CROWDED) {
      if (!force && cy.__etcBig && cy.__etcCrowded && cy.__etcSig === signature(cy)) { return; }
      cy.__etcBig = true;
      cy.__etcCrowded = true;
      hoverLabels(cy);
      cy.style().selector("node").style(BASE.node).selector("edge").style(BASE.edge).update();
      labelsOutside(cy);
      cy.__etcSig = signature(cy);
      return;
    }
    if (cy.__etcCrowded) { cy.nodes().removeStyle(OUTSIDE); cy.__etcCrowded = false; }
    if (!force && cy.__etcBig && Math.abs(parseFloat(n.style("font-size")) - cy.__etcPx) < 0.01) { return; }
    cy.__etcBig = true;
    cy.fit(undefined, 28);
    var z = cy.zoom() || 1;
    var size = Math.max(38, NODE_PX / z);
    var px = Math.ceil(10 * (LABEL_PX + 0.5) / z) / 10;
    cy.__etcPx = px;
    cy.style().selector("node").style({"font-size": px, width: size, height: size})
      .selector("edge").style({"font-size": px, "control-point-step-size": CURVE * px}).update();
  }
  window.setInterval(function () { if (presenting()) { sizeDrawing(false); } }, 700);

  /* The plots as large as the screen allows (issue 17): presenting, each tab's figure ends
     FIT_GAP px above the viewport's bottom edge (measured from where it starts on the page,
     unscrolled), never below FIT_MIN px; the CSS (.presenting rules in style.css) reads the
     three heights. The Compare figure takes the same height, all its rows of panels: its
     own (270 px a row, 752 px for the default five rules) put the second row below the
     fold at 1366x768, and a class does not watch the teacher scroll. */
  var FIT_GAP = 10, FIT_MIN = 300, GRID_PAD = 9;
  var FIT_VARS = ["--plot-h-fit", "--sweep-h", "--compare-h"];

  function shownTop(el) {
    if (!el || !el.getClientRects().length) { return null; }
    return el.getBoundingClientRect().top + window.scrollY;
  }

  function fitHeights() {
    var page = document.getElementById("page");
    if (!page) { return false; }
    var before = FIT_VARS.map(function (v) { return page.style.getPropertyValue(v); }).join();
    if (!presenting()) {
      FIT_VARS.forEach(function (v) { page.style.removeProperty(v); });
    } else {
      /* the stepped instant's bar at the foot of the screen (style.css) is room taken */
      var bar = document.querySelector("#event-panel .event-head");
      var H = window.innerHeight - (bar && bar.getClientRects().length ? bar.offsetHeight : 0);
      var room = function (top, pad) {
        return Math.max(FIT_MIN, Math.floor(H - top - pad - FIT_GAP)) + "px"; };
      var grid = document.querySelector(".plots-grid"), gt = shownTop(grid);
      if (gt !== null) { page.style.setProperty("--plot-h-fit", room(gt, GRID_PAD)); }
      var sweep = document.getElementById("fig-sweep"), st = shownTop(sweep);
      if (st !== null) { page.style.setProperty("--sweep-h", room(st, 0)); }
      var cmp = document.getElementById("fig-compare"), ct = shownTop(cmp);
      if (ct !== null) { page.style.setProperty("--compare-h", room(ct, 0)); }
    }
    var after = FIT_VARS.map(function (v) { return page.style.getPropertyValue(v); }).join();
    return before !== after;
  }

  /* The Compare figure presenting (small multiples, any number of rows, or the overlay):
     its height is the room left (--compare-h); leaving, its own comes back. */
  function compareHeight(el) {
    if (!el.closest("#fig-compare")) { return null; }
    var page = document.getElementById("page");
    var want = parseFloat(page && page.style.getPropertyValue("--compare-h"));
    return presenting() && want ? want : null;
  }

  var resizing = null;
  function refit() {
    if (fitHeights()) {
      if (resizing) { window.clearTimeout(resizing); }
      resizing = window.setTimeout(function () {
        resizing = null;
        window.dispatchEvent(new Event("resize"));
        document.querySelectorAll("#fig-compare .js-plotly-plot").forEach(apply);
      }, 60);
    }
  }
  window.addEventListener("resize", function () { window.requestAnimationFrame(refit); });
  /* a step shows (or a new run clears) the instant's bar: the plots make room for it */
  new MutationObserver(function (records) {
    var step = records.some(function (r) {
      var t = r.target;
      return t.nodeType === 1 && (t.id === "event-panel" || (t.closest && t.closest("#event-panel")));
    });
    if (step && presenting()) { window.requestAnimationFrame(refit); }
  }).observe(document.documentElement, {childList: true, subtree: true});

  function watch(el) {
    if (el.__etcPresent) { return; }
    el.__etcPresent = true;
    if (el.on) { el.on("plotly_afterplot", function () { apply(el); }); }
    apply(el);
  }

  /* The per-agent parameter boxes are as wide as what they hold: the admissible range and
     default of their placeholder ("(0, 4.152) · 2.076", written by the server for the graph)
     or the typed value, whichever is longer, at the box's own font (normal or presenting).
     At a fixed 8.5em they cut "[0, inf) · 0" (issue 17). */
  var BOX_MIN_EM = 4, BOX_MAX_EM = 22, measure = null;

  function textPx(text, font) {
    measure = measure || document.createElement("canvas").getContext("2d");
    measure.font = font;
    return measure.measureText(text).width;
  }

  function fitBoxes() {
    document.querySelectorAll("#dist-row input").forEach(function (inp) {
      var box = inp.closest(".dash-input-container") || inp;
      if (!inp.getClientRects().length) { return; }
      var cs = getComputedStyle(inp), em = parseFloat(cs.fontSize) || 14;
      var font = cs.fontStyle + " " + cs.fontWeight + " " + cs.fontSize + " " + cs.fontFamily;
      var text = Math.max(textPx(inp.placeholder || "", font), textPx(inp.value || "", font));
      var pad = parseFloat(cs.paddingLeft) + parseFloat(cs.paddingRight) +
                parseFloat(cs.borderLeftWidth) + parseFloat(cs.borderRightWidth);
      var w = Math.ceil(Math.min(BOX_MAX_EM * em, Math.max(BOX_MIN_EM * em, text + pad + 6)));
      if (box.style.width !== w + "px") { box.style.width = w + "px"; }
    });
  }
  document.addEventListener("input", function (ev) {
    if (ev.target && ev.target.closest && ev.target.closest("#dist-row")) { fitBoxes(); }
  });
  var boxesSeen = null;
  function watchBoxes() {          /* placeholders and shown fields change with the rule */
    var row = document.getElementById("dist-row");
    if (!row || row === boxesSeen) { return; }
    boxesSeen = row;
    new MutationObserver(function () { window.requestAnimationFrame(fitBoxes); })
      .observe(row, {attributes: true, subtree: true, attributeFilter: ["placeholder", "style"]});
  }

  function scan() {
    watchBoxes();
    fitBoxes();
    document.querySelectorAll(".js-plotly-plot").forEach(watch);
    refit();
  }

  var pending = false;
  new MutationObserver(function () {
    if (pending) { return; }
    pending = true;
    window.requestAnimationFrame(function () { pending = false; scan(); });
  }).observe(document.documentElement, {childList: true, subtree: true});

  window.dash_clientside.etc = Object.assign({}, window.dash_clientside.etc, {
    togglePresentation: function (clicks, on) {
      if (!clicks) { return window.dash_clientside.no_update; }
      return !on;
    },
    showPresentation: function (on) {
      var page = document.getElementById("page");
      if (page) { page.classList.toggle("presenting", !!on); }
      fitHeights();
      fitBoxes();
      document.querySelectorAll(".js-plotly-plot").forEach(apply);
      window.setTimeout(function () { sizeDrawing(true); if (!on) { var cy = cyOf(); if (cy) { cy.fit(undefined, 20); } } }, 120);
      // plots re-measure their containers: the columns change width with the mode
      window.setTimeout(function () { window.dispatchEvent(new Event("resize")); }, 50);
      return [on ? "page presenting" : "page",
              on ? "✕ Leave presentation" : "Presentation",
              on ? "true" : "false"];
    }
  });
})();
