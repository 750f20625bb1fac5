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
     it); the figure's own placement comes back on leaving. */
  var BELOW = {"legend.orientation": "h", "legend.xref": "paper", "legend.x": 0,
               "legend.xanchor": "left", "legend.yref": "container", "legend.y": 0,
               "legend.yanchor": "bottom"};
  var PLACE = ["orientation", "xref", "x", "xanchor", "yref", "y", "yanchor"];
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
     their bottom) 22 px, any other with a smaller size of its own 18 px. */
  function bigAnnotations(el) {
    var out = {};
    (el.layout.annotations || []).forEach(function (a, i) {
      var size = a.font && a.font.size;
      var panel = a.yref === "paper" && a.yanchor === "bottom" && a.y >= 0.99 && !a.showarrow;
      if (panel) { out["annotations[" + i + "].font.size"] = 22; }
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
      var back = own(el, keys);
      (el.layout.annotations || []).forEach(function (a, i) {
        back["annotations[" + i + "].font.size"] = (a.font && a.font.size) || null;
      });
      el.__etcBack = back;
      window.Plotly.relayout(el, Object.assign({}, BIG, atTop(el) ? topLegend(el) : BELOW,
                                               atTop(el) ? bigAnnotations(el) : {}));
      return;
    }
    if (on && atTop(el)) {          /* the legend's height at 18 px, once it is drawn */
      var want = topLegend(el), t = el.layout.margin && el.layout.margin.t;
      if (Math.abs((t || 0) - want["margin.t"]) > 2) { window.Plotly.relayout(el, want); }
    }
    if (!on && size === BIG["font.size"]) {
      window.Plotly.relayout(el, Object.assign({}, NORMAL, el.__etcBack || {}));
    }
  }

  /* The drawing: fitted to its canvas, node labels and weights >= 18 px on screen
     (font-size x zoom; the stylesheet's 15 / 12 px at zoom 0.6 were 9-10 px) where the
     room between the agents allows: a node never grows past its data "size" of a
     crowded drawing (app/editor/elements.py shrinks it with the gap to its neighbour,
     a 40-agent ring's nodes are about 15 px), and its label fills at most 55 % of it.
     The stylesheet the server sends (playback colours) replaces these rules: re-applied. */
  var LABEL_PX = 18, NODE_PX = 44;
  var BASE = {node: {"font-size": "data(fs)", width: "data(size)", height: "data(size)"},
              edge: {"font-size": "data(efs)"}};

  function cyOf() {
    var c = document.getElementById("cyto");
    var reg = c && (c._cyreg || (c.firstElementChild && c.firstElementChild._cyreg));
    return reg && reg.cy;
  }

  function sizeDrawing(force) {
    var cy = cyOf();
    if (!cy || !cy.nodes().length) { return; }
    var on = presenting();
    if (!on) {
      if (cy.__etcBig) {
        cy.__etcBig = false;
        cy.style().selector("node").style(BASE.node).selector("edge").style(BASE.edge).update();
      }
      return;
    }
    var n = cy.nodes()[0];
    if (!force && cy.__etcBig && Math.abs(parseFloat(n.style("font-size")) - cy.__etcPx) < 0.01) { return; }
    cy.__etcBig = true;
    cy.fit(undefined, 28);
    var z = cy.zoom() || 1;
    var room = parseFloat(n.data("size")) || 38;
    var size = room < 38 ? room : Math.max(38, NODE_PX / z);
    var px = Math.min(Math.ceil(10 * (LABEL_PX + 0.5) / z) / 10, room < 38 ? parseFloat(n.data("fs")) : Infinity);
    cy.__etcPx = px;
    cy.style().selector("node").style({"font-size": px, width: size, height: size})
      .selector("edge").style({"font-size": room < 38 ? "data(efs)" : px}).update();
  }
  window.setInterval(function () { if (presenting()) { sizeDrawing(false); } }, 700);

  function watch(el) {
    if (el.__etcPresent) { return; }
    el.__etcPresent = true;
    if (el.on) { el.on("plotly_afterplot", function () { apply(el); }); }
    apply(el);
  }

  function scan() {
    document.querySelectorAll(".js-plotly-plot").forEach(watch);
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
