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
      var back = own(el, keys);
      (el.layout.annotations || []).forEach(function (a, i) {
        back["annotations[" + i + "].font.size"] = (a.font && a.font.size) || null;
      });
      el.__etcBack = back;
      el.__etcOwnHeight = el.layout.height;     /* a new figure: its own height */
      var ch = compareHeight(el);
      if (ch) { back.height = el.layout.height; }
      var cmpFig = !!el.closest("#fig-compare");
      window.Plotly.relayout(el, Object.assign({}, BIG, atTop(el) ? topLegend(el) : BELOW,
                                               atTop(el) ? bigAnnotations(el) : {},
                                               cmpFig ? bigAnnotations(el, 18) : {},
                                               ch ? {height: ch} : {}));
      return;
    }
    if (on) {                        /* the room left changed (a message, the viewport) */
      var h = compareHeight(el);
      if (h && Math.abs((el.layout.height || 0) - h) > 2) {
        if (el.__etcBack && !("height" in el.__etcBack)) { el.__etcBack.height = el.__etcOwnHeight; }
        window.Plotly.relayout(el, {height: h});
      }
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

  /* The plots as large as the screen allows (issue 17): presenting, each tab's figure ends
     FIT_GAP px above the viewport's bottom edge (measured from where it starts on the page,
     unscrolled), never below FIT_MIN px; the CSS (.presenting rules in style.css) reads the
     three heights. A Compare figure of one row of panels takes the same height (its own is
     a fixed 430-520 px); one of several rows keeps its own and scrolls. */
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
      var H = window.innerHeight, room = function (top, pad) {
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

  /* A one-row Compare figure (small multiples of up to 3 rules, or the overlay) presenting:
     its height is the room left (--compare-h); leaving, its own comes back. */
  function compareHeight(el) {
    if (!el.closest("#fig-compare")) { return null; }
    var page = document.getElementById("page");
    var want = parseFloat(page && page.style.getPropertyValue("--compare-h"));
    var own = el.__etcOwnHeight !== undefined ? el.__etcOwnHeight : el.layout.height;
    return presenting() && want && own && own <= 620 ? want : null;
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
