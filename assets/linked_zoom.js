/* Linked time axes: zooming or panning t in one Simulate panel applies it to the others.
   Runs entirely in the browser (Plotly.relayout on the sibling graphs). */
window.dash_clientside = Object.assign({}, window.dash_clientside);
window.dash_clientside.etc = Object.assign({}, window.dash_clientside.etc, {
    linkTime: function (r1, r2, r3) {
      var ids = ["fig-traj", "fig-lyap", "fig-int"];
      var ctx = window.dash_clientside.callback_context;
      if (!ctx || !ctx.triggered || !ctx.triggered.length) { return window.dash_clientside.no_update; }
      var src = ctx.triggered[0].prop_id.split(".")[0];
      var ev = ctx.triggered[0].value || {};
      var upd = null;
      if (ev["xaxis.range[0]"] !== undefined) {
        upd = {"xaxis.range": [ev["xaxis.range[0]"], ev["xaxis.range[1]"]]};
      } else if (ev["xaxis.range"]) {
        upd = {"xaxis.range": ev["xaxis.range"]};
      } else if (ev["xaxis.autorange"]) {
        upd = {"xaxis.autorange": true};
      }
      if (!upd) { return window.dash_clientside.no_update; }
      ids.forEach(function (id) {
        if (id === src) { return; }
        var el = document.querySelector("#" + id + " .js-plotly-plot");
        if (!el || !el.layout) { return; }
        var cur = el.layout.xaxis && el.layout.xaxis.range;
        var want = upd["xaxis.range"];
        if (want && cur && Math.abs(cur[0] - want[0]) < 1e-12 && Math.abs(cur[1] - want[1]) < 1e-12) { return; }
        window.Plotly.relayout(el, upd);
      });
      return window.dash_clientside.no_update;
    }
});
