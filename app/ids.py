"""Component ids, in one place so layout, callbacks and tests agree."""

GRAPH_STORE = "graph-store"
X0_STORE = "x0-store"
SIM_STORE = "sim-store"
PENDING_SOURCE = "edge-source-store"
#: the gamma sweep on screen (what the export panel saves); the other four are the
#: versions of it that reach the browser (app/callbacks/sweep.py)
SWEEP_STORE = "sweep-store"
SWEEP_PENDING = "sweep-pending"    # the placeholder, at Start
SWEEP_LIVE = "sweep-live"          # the background job's progress
SWEEP_RESULT = "sweep-result"      # the background job's result ...
SWEEP_FINAL = "sweep-final"        # ... relayed, or the Cancel
SWEEP_HANDOFF = "sweep-handoff"    # Start hands a sweep too large to answer at once to the job

CYTO = "cyto"
PRESET, PRESET_N, PRESET_SEED, PRESET_LOAD, PRESET_MSG = (
    "preset", "preset-n", "preset-seed", "preset-load", "preset-msg")
ADD_NODE, DRAW_EDGE, EDGE_SRC, EDGE_TGT, EDGE_WEIGHT, ADD_EDGE = (
    "add-node", "draw-edge", "edge-src", "edge-tgt", "edge-weight", "add-edge")
SET_WEIGHT, DELETE, LAYOUT, EDITOR_MSG = "set-weight", "delete-selected", "layout-select", "editor-msg"
UPLOAD, UPLOAD_MSG, DOWNLOAD_FMT, DOWNLOAD_BTN, DOWNLOAD = (
    "upload", "upload-msg", "download-format", "download-btn", "download")
MATRIX, MATRIX_MSG = "matrix", "matrix-msg"

RULE, RULE_MSG, FORMULA = "rule", "rule-msg", "rule-formula"
GAMMA_SLIDER, GAMMA_INPUT, GAMMA_MSG = "gamma-slider", "gamma-input", "gamma-msg"
A_INPUT, A_MSG = "a-input", "a-msg"
GAMMA_WHY, A_WHY = "gamma-why", "a-why"     # "not used" beside a field its rule ignores
GAMMA_BOX, A_BOX = "gamma-box", "a-box"     # the fields' boxes: their hover text says why
X0_MODE, X0_SEED, X0_TEXT, X0_MSG = "x0-mode", "x0-seed", "x0-text", "x0-msg"
T_END, TOL, RUN_MSG, SIM_MSG = "t-end", "tol", "run-msg", "sim-msg"
DIAGNOSTICS = "diagnostics"

TABS = "tabs"
FIG_TRAJ, FIG_LYAP, FIG_INT, STATS = "fig-traj", "fig-lyap", "fig-int", "stats"

PLAY_BTN, PLAY_SLIDER, PLAY_INTERVAL, PLAY_COLOUR, PLAY_LABEL = (
    "play-btn", "play-slider", "play-interval", "play-colour", "play-label")

COMPARE_RULES, COMPARE_MODE, COMPARE_RUN, FIG_COMPARE, COMPARE_TABLE, COMPARE_MSG = (
    "compare-rules", "compare-mode", "compare-run", "fig-compare", "compare-table", "compare-msg")
COMPARE_ORACLE = "compare-oracle"

SWEEP_RULE, SWEEP_GMIN, SWEEP_GMAX, SWEEP_STEPS, SWEEP_RUNS, SWEEP_SEED = (
    "sweep-rule", "sweep-gmin", "sweep-gmax", "sweep-steps", "sweep-runs", "sweep-seed")
SWEEP_START, SWEEP_CANCEL, SWEEP_PROGRESS, SWEEP_LABEL = (
    "sweep-start", "sweep-cancel", "sweep-progress", "sweep-label")
FIG_SWEEP, SWEEP_TABLE, SWEEP_MSG = "fig-sweep", "sweep-table", "sweep-msg"

# Export panel and shareable scenarios (app/components/export.py, app/callbacks/export.py)
EXPORT_FIGURE, EXPORT_FORMAT, EXPORT_WIDTH, EXPORT_HEIGHT, EXPORT_SCALE, EXPORT_NAME = (
    "export-figure", "export-format", "export-width", "export-height", "export-scale", "export-name")
EXPORT_FIG_BTN, EXPORT_FIG_MSG, EXPORT_FIG_DOWNLOAD = (
    "export-fig-btn", "export-fig-msg", "export-fig-download")
EXPORT_TABLE, EXPORT_TABLE_FMT, EXPORT_TABLE_BTN, EXPORT_EVENTS_BTN = (
    "export-table", "export-table-format", "export-table-btn", "export-events-btn")
EXPORT_GRAPH_FMT, EXPORT_GRAPH_BTN, EXPORT_DATA_MSG, EXPORT_DATA_DOWNLOAD = (
    "export-graph-format", "export-graph-btn", "export-data-msg", "export-data-download")
LOCATION = "location"
SHARE_BTN, SHARE_URL, SHARE_COPY, SHARE_JSON_BTN, SHARE_DOWNLOAD, SCENARIO_UPLOAD, SHARE_MSG = (
    "share-btn", "share-url", "share-copy", "share-json-btn", "share-download", "scenario-upload",
    "share-msg")

# --- layout (lead) ---
PAGE = "page"                        # the page root; its class carries presentation mode
PRESENT_BTN = "present-btn"          # header toggle: presentation mode
PRESENT_STORE = "present-store"      # per-tab: is presentation mode on (session storage)
# --- playback ---
PLAY_CONFIG, PLAY_CLOCK = "play-config", "play-clock"
EVENT_PREV, EVENT_NEXT, EVENT_STEP, EVENT_PANEL = "event-prev", "event-next", "event-step", "event-panel"
PLAY_GIF_BTN, PLAY_GIF_DOWNLOAD, PLAY_GIF_MSG = "play-gif-btn", "play-gif-download", "play-gif-msg"
# --- graph editor (app/components/graph_editor.py, app/callbacks/graph_editor.py) ---
#: everything that edits the graph (tools rows, files, matrix): presentation mode collapses it
EDITOR_TOOLS = "editor-tools"
NEW_GRAPH, UNDO, REDO, HISTORY_STORE = "new-graph", "undo", "redo", "graph-history"
#: a click on the empty drawing, written by assets/editor.js: {"x", "y"} (cytoscape px), "n"
CANVAS_TAP = "canvas-tap"
# --- truth & response budget (agents chooser) ---
AGENTS, AGENTS_MSG = "agents-picked", "agents-msg"
# --- per-agent rules (app/components/distributed_params.py) ---
from types import MappingProxyType as _ReadOnly  # noqa: E402  (append-only section)

DIST_ROW, DIST_MSG = "dist-row", "dist-msg"
#: one text field per parameter of the per-agent rules, keyed by the package's name
DIST_FIELDS = _ReadOnly({
    "sigma": "dist-sigma", "a": "dist-a", "c0": "dist-c0", "c1": "dist-c1",
    "alpha": "dist-alpha", "beta": "dist-beta", "theta": "dist-theta", "period": "dist-period",
    "ties": "dist-ties"})

# --- sweep and export (app/components/sweep.py, app/components/export.py) ---
SWEEP_PAPER_NOTE = "sweep-paper-note"    # why the paper's markers differ, beside the sweep plot
EXPORT_FIG_BUSY = "export-fig-busy"      # "rendering …" while a figure export runs
# --- pbcast ---
#: the one-line legend of the broadcast rings beside the playback (assets/playback.js fills it)
PLAY_BROADCAST_NOTE = "play-broadcast-note"
# --- pasweep (a per-agent rule's parameter sweep: app/components/sweep.py) ---
SWEEP_PARAM = "sweep-param"              # the parameter a per-agent rule's sweep varies
SWEEP_PARAM_FIELD = "sweep-param-field"  # its field (hidden for a centralised rule)
SWEEP_FROM_LABEL = "sweep-from-label"    # "γ from" or "α from", ...
SWEEP_AXIS = "sweep-axis"                # what the from/to fields hold now: "gamma" or a parameter
SWEEP_PARAM_RANGE = "sweep-param-range"  # the parameter's admissible range on this graph
