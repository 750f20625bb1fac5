/* gamma slider <-> numeric field, in the browser: a typed gamma reaches the
   simulation without a server round trip first. The server still validates
   gamma (consensus.centralised.rules.check_gamma) in every callback that uses it. */
window.dash_clientside = Object.assign({}, window.dash_clientside);
window.dash_clientside.etc = Object.assign({}, window.dash_clientside.etc, {
  syncGamma: function (slider, typed, dragged) {
    var nu = window.dash_clientside.no_update;
    var ctx = window.dash_clientside.callback_context;
    var src = ctx && ctx.triggered && ctx.triggered.length ? ctx.triggered[0].prop_id.split(".")[0] : "";
    if (ctx && ctx.triggered && ctx.triggered.length && ctx.triggered[0].prop_id === "gamma-slider.drag_value") {
      /* the slider held and moved: the field shows the value the plots follow */
      return dragged === null || dragged === undefined ? [nu, nu, nu] : [nu, dragged, ""];
    }
    if (src === "gamma-input") {
      /* a text field (issue 17, trap 8): what was typed stays in it, the message says why;
         Number(), not parseFloat(): "0.3abc" is not 0.3 */
      var text = typed === null || typed === undefined ? "" : String(typed).trim();
      var g = text === "" ? NaN : Number(text);
      if (!isFinite(g)) {
        return [nu, nu, "γ: must be a number in the open interval (0, 1), got " +
                (text === "" ? "nothing" : "'" + text + "'")];
      }
      if (!(g > 0 && g < 1)) {
        return [nu, nu, "γ: must lie in the open interval (0, 1), got " + text];
      }
      return [g, nu, ""];
    }
    return [nu, slider, ""];
  }
});
