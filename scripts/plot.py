#!/usr/bin/python3
"""plot.py — figures of a gearsweep result directory.

Reads what `gearsweep sim -o DIR`, `gearsweep run SPEC -o DIR` and `gearsweep hbm -o DIR` write:
  summary.csv      one row per job (per job and branch with continuation = both): job,
                   <axis columns>, [direction,] status, <obs>_<stat>_um, force_ratio, regime,
                   steps, rhs_evals [, period, f_dom_order, transient_s, message]; the axes
                   are the columns between job and status other than direction, which may
                   also come last; up and down rows may share a job id
  poincare.npy     float64 rows: job, k, t, y_p z_p y_g z_g x, their 5 velocities, delta_y
                   (SI) [, direction +1 up / -1 down]; columns named by the manifest's
                   poincare_columns when it has them
  timeseries.npy   (sim) / timeseries_<job>[_up|_down].npy (run): rows t, 5 displacements,
                   5 velocities, delta_y, F_y (SI: s, m, m/s, N)
  spectrum.csv     (sim) freq_hz, order, <obs>_um amplitudes (a run's spectra are computed
                   here from the kept time series, the same way)
  manifest.json    only for the fixed values named in titles: a run's spec text, or the
                   "given" [model] keys of a sim's or hbm's (and the job a `sim --job` re-ran);
                   a missing or unreadable manifest just leaves them out
  frf.csv          (hbm; a directory without summary.csv) one row per continuation point,
                   read by column name: the parameter (first column), <obs>_p2p_um,
                   <obs>_mean_um, stable, bifurcation, bifurcation_at

Kinds of figure (one subcommand each; `all` draws every kind the directory supports):
  bifurcation  swept parameter vs the Poincaré samples of one coordinate; the up and down
               continuation branches in two colours; --lyapunov adds under each diagram a
               panel of λ₁ ± lyap_1_err on the same axis, the backgrounds of both shaded by
               `dynamics` (needs a run with lyapunov ≥ 1; with both branches the upper half
               of the background is the up branch's, the lower half the down branch's)
  amplitude    p2p (or another statistic) of observables vs the swept parameter
  time         time history of one job: the last 40 mesh periods of its window (--whole:
               all of it; --t-range: any part)
  spectrum     amplitude spectrum of one job, x axis in mesh orders (MODEL.md §2: ω_m = z_p Ω)
  phase        phase portrait (coordinate vs its velocity) of one job with its Poincaré points
  map          two-parameter sweep: one map coloured by detected period, one by p2p
  frf          harmonic balance: the response curve, stable solid, unstable dashed, each
               change of stability (fold, pd, ns) marked and labelled with its parameter
  basins       a [basins] grid run after `gearsweep attractors DIR`: the starting plane
               coloured by the attractor each start ends on, the attractors' own Poincaré
               points marked (one panel per sweep point, --where picks one)
  fractions    a [basins] run after `gearsweep attractors DIR`: each attractor's share of
               the starts against the swept parameter, stacked
  curves       `gearsweep shoot` with curve_param: the bifurcation curves in two parameters
               (bifurcation_curves.csv), with --map RUNDIR over that grid sweep's `dynamics`
The bifurcation kind's --branches SHOOTDIR draws a `gearsweep shoot` directory's branches over
the Poincaré dots (stable solid, unstable dashed, bifurcations marked and labelled).

Examples:
  plot.py all out/speed                               every figure, into out/speed/
  plot.py bifurcation out/bif --coord z_p --format svg
  plot.py amplitude out/speed_clearance --obs y_p,z_p,force_ratio --where bearing_clearance_um=0
  plot.py phase out/smoke --job 3 -o phase.png --size 6x6 --dpi 150
  plot.py map out/speed_clearance --stat rms
  plot.py frf out/hbm --obs y_p,delta_y_h2_um
  plot.py bifurcation out/speed --branches out/shoot
  plot.py curves out/curves --map out/speed_backlash
  plot.py time out/smoke --where speed_rpm=800 --where bearing_clearance_um=20 --whole
  make plot RUN=out/speed [PLOT_KIND=bifurcation] [PLOT_ARGS='--coord z_p']

Displacements are shown in μm and velocities in mm/s; MODEL.md §8 reads the paper's
"amplitude" as peak-to-peak, which is the default statistic here.

Exit status: 0 ok, 2 bad input (missing file, wrong columns, unknown job…), 3 numpy or
matplotlib missing (install them with `scripts/install_deps.sh plot`).
"""

import argparse
import collections
import configparser
import csv
import json
import math
import os
import sys

try:
    import numpy as np
except ImportError:  # reported in main(), where the user sees a message instead of a traceback
    np = None

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

PROG = "plot.py"

# State layout shared by poincare.npy (after job, k, t) and the time series (after t):
# MODEL.md §1, q = (y_p, z_p, y_g, z_g, x), then the velocities, then δ_y (§5).
COORDS = gsresult.COORDS
TS_COLS = gsresult.TS_COLS
PC_COLS = gsresult.PC_COLS
OBS = gsresult.OBS
STATS = gsresult.STATS

# Human-readable names of observables and axes; units come from unit_of().
NAMES = {
    "y_p": "pinion radial y_p", "z_p": "pinion axial z_p", "y_g": "ring radial y_g",
    "z_g": "ring axial z_g", "x": "transmission error x", "delta_y": "mesh deflection δ_y",
    "F_y": "mesh force F_y",
    "speed_rpm": "pinion speed n", "torque_Nm": "input torque T_at",
    "torque_fluct": "torque fluctuation τ", "bearing_clearance_um": "bearing clearance b_b",
    "backlash_um": "total backlash 2b", "te_um": "transmission error e_r",
    "mesh_k": "mean mesh stiffness k̄_m", "mesh_k_var": "mesh stiffness variation ε_k",
    "mesh_c": "mesh damping c_m", "cone_angle_deg": "cone angle δ",
    "force_ratio": "mesh force ratio max F_y / (T_at/r_p)", "f_dom_order": "dominant line of y_p [mesh orders]",
    "transient_s": "transient integrated [s]",
}
SHORT_NAMES = {"force_ratio": "max F_y r_p / T_at", "f_dom_order": "dominant order",
               "transient_s": "transient [s]"}
STAT_NAMES = {"mean": "mean", "min": "min", "max": "max", "p2p": "peak-to-peak", "rms": "RMS"}
# Units of what is not a parameter (a parameter's is the key table's, PARAM_UNITS); the rest
# by the column's suffix (summary.csv's <obs>_<stat>_um).
UNITS = {"F_y": "N", "t": "s"}
SUFFIX_UNITS = [("_rpm", "r/min"), ("_um", "μm"), ("_mm", "mm"), ("_deg", "deg"), ("_Nm", "N m")]
# The parameters' symbols and units (MODEL.md §7) from the program's key table
# (`gearsweep params --json`, gsresult.param_keys), so that legends and titles say
# "b_b = 20 μm" where the axes say "bearing clearance b_b [μm]".
SYMBOLS = {k: e["symbol"] for k, e in gsresult.param_keys().items() if e["symbol"]}
PARAM_UNITS = {k: e["unit"] for k, e in gsresult.param_keys().items()}

# MODEL.md §7 defaults, used only to place mesh orders when neither the axes nor the
# manifest give the speed or the tooth count.
DEFAULT_SPEED_RPM = float(gsresult.param_default("speed_rpm"))
DEFAULT_TEETH_PINION = float(gsresult.param_default("teeth_pinion"))


class UserError(Exception):
    """Bad input: reported as one line on stderr, exit status 2."""


def unit_of(name):
    if name in PARAM_UNITS:
        return PARAM_UNITS[name]
    if name in UNITS:
        return UNITS[name]
    for suf, unit in SUFFIX_UNITS:
        if name.endswith(suf):
            return unit
    return ""


def label(name):
    """Axis label of a summary column or parameter: readable name and unit."""
    unit = unit_of(name)
    text = NAMES.get(name, name)
    return "%s [%s]" % (text, unit) if unit else text


def value_text(name, value):
    """'b_b = 20 μm' for a parameter and its value (the raw key when it has no symbol)."""
    unit = unit_of(name)
    v = value if isinstance(value, str) else fmt_value(value)
    if name in SYMBOLS:
        return "%s = %s%s" % (SYMBOLS[name], v, " " + unit if unit and unit != "periods" else "")
    return "%s = %s" % (name, v)


def coord_scale(coord):
    """Factor and unit that turn the SI value of a state coordinate into what is shown."""
    if coord.startswith("v_"):
        return 1e3, "mm/s"
    if coord == "F_y":
        return 1.0, "N"
    return 1e6, "μm"


def coord_label(coord):
    scale, unit = coord_scale(coord)
    if coord.startswith("v_"):
        base = coord[2:]
        return "velocity of %s [%s]" % (NAMES.get(base, base), unit)
    return "%s [%s]" % (NAMES.get(coord, coord), unit)


def fmt_value(v):
    if isinstance(v, float):
        return "%g" % v
    return str(v)


# ---------------------------------------------------------------------------------------
# Reading a result directory
# ---------------------------------------------------------------------------------------

def need_file(path, what):
    if not os.path.isfile(path):
        raise UserError("%s: no such file (%s)" % (path, what))
    return path


def to_float(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


class Columns:
    """A CSV file read as named columns of text (self.raw), with its path and header."""

    def has(self, col):
        return col in self.raw

    def num(self, col):
        if col not in self.raw:
            raise UserError("%s: no column '%s' (columns: %s)" % (self.path, col, ", ".join(self.header)))
        return np.array([to_float(v) for v in self.raw[col]])


class Summary(Columns):
    """summary.csv as columns; axes = the columns between `job` and `status` other than
    `direction` (which the sweep engine puts there with continuation = both, and which may
    also come last).  Up and down rows may share a job id: a row is (job, direction)."""

    def __init__(self, path):
        need_file(path, "the summary every gearsweep result directory has")
        try:
            rows = gsresult.read_csv_table(path)
        except (OSError, UnicodeDecodeError, csv.Error) as e:
            raise UserError("%s: cannot read: %s" % (path, e))
        if not rows:
            raise UserError("%s: empty file" % path)
        header = [h.strip() for h in rows[0]]
        self.path = path
        self.header = header
        if not header or header[0] != "job" or "status" not in header:
            raise UserError("%s: not a gearsweep summary: the header must start with 'job' and "
                            "hold 'status' (it starts %s)" % (path, ",".join(header[:4])))
        # [basins] runs put the start index and coordinates (start, start_<coord>_<unit>) there too
        self.axes = [h for h in header[1:header.index("status")]
                     if h != "direction" and h != "start" and not h.startswith("start_")]
        body = [r for r in rows[1:] if r and any(c.strip() for c in r)]
        for i, r in enumerate(body):
            if len(r) != len(header):
                raise UserError("%s:%d: %d fields, the header has %d" % (path, i + 2, len(r), len(header)))
        if not body:
            raise UserError("%s: no job rows" % path)
        self.raw = {h: [r[j].strip() for r in body] for j, h in enumerate(header)}
        self.n = len(body)
        try:
            self.job = np.array([int(float(v)) for v in self.raw["job"]])
        except ValueError:
            raise UserError("%s: column 'job' holds a value that is not an integer" % path)
        self.ok = np.array([s == "ok" for s in self.raw["status"]])
        self.dirs = self.directions()
        self.row_of = {}
        for i, (j, d) in enumerate(zip(self.job, self.dirs)):
            if (int(j), d) in self.row_of:
                raise UserError("%s:%d: job %d%s appears twice" % (path, i + 2, j, "" if d == "none" else " " + d))
            self.row_of[(int(j), d)] = i

    def find_row(self, job, direction=None):
        """Row of job (and direction): with direction None, the only row of that job, or its
        up row when it has two; -1 if there is none."""
        if direction is not None:
            r = self.row_of.get((job, direction), -1)
            if r < 0 and (job, "none") in self.row_of:
                r = self.row_of[(job, "none")]
            return r
        for d in ("none", "up", "down"):
            if (job, d) in self.row_of:
                return self.row_of[(job, d)]
        return -1

    def directions(self):
        if "direction" in self.raw:
            return np.array([d if d else "none" for d in self.raw["direction"]])
        return np.array(["none"] * self.n)


def axis_positions(values):
    """Numeric positions of an axis column, or (index positions, tick labels) if the axis
    is categorical (a list axis of e.g. mesh_k_shape)."""
    nums = np.array([to_float(v) for v in values])
    if np.all(np.isfinite(nums)):
        return nums, None
    cats = []
    for v in values:
        if v not in cats:
            cats.append(v)
    return np.array([float(cats.index(v)) for v in values]), cats


def load_npy(path, what, ncols):
    need_file(path, what)
    try:
        a = gsresult.load_npy(path)
    except (OSError, ValueError) as e:
        raise UserError("%s: not a readable .npy file: %s" % (path, e))
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, ncols)
    if a.ndim != 2 or a.shape[1] != ncols:
        raise UserError("%s: expected a 2-D array of %d columns (%s), found shape %s"
                        % (path, ncols, what, a.shape))
    return a.astype(float)


def read_manifest(run_dir):
    return gsresult.read_manifest(run_dir)


def load_poincare(run_dir, summ):
    """poincare.npy as (samples in PC_COLS order, summary row of each sample or -1).
    Columns: named by the manifest's poincare_columns when it has them, else job, k, t,
    10 states, delta_y, with a 15th column direction (+1 up, -1 down) as the sweep engine
    writes for continuation = both (gsresult.poincare_names)."""
    path = os.path.join(run_dir, "poincare.npy")
    need_file(path, "the Poincaré samples `gearsweep run` writes")
    try:
        a = gsresult.load_poincare(run_dir)
    except (OSError, ValueError) as e:
        raise UserError("%s: not a readable .npy file: %s" % (path, e))
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, len(PC_COLS))
    names = gsresult.poincare_names(run_dir, a.shape[1]) if a.ndim == 2 else None
    if names is None or any(n not in names for n in PC_COLS):
        raise UserError("%s: expected a 2-D array of %d columns (job, k, t, 10 states, delta_y[, direction]), "
                        "found shape %s" % (path, len(PC_COLS), a.shape))
    a = a.astype(float)
    pc = a[:, [names.index(n) for n in PC_COLS]]
    if "direction" in names:
        dcol = a[:, names.index("direction")]
        sdir = np.where(dcol > 0, "up", np.where(dcol < 0, "down", "none"))
    else:
        sdir = np.array(["none"] * len(a))
    shared = len(set(summ.job.tolist())) < summ.n  # up and down rows share job ids
    rows = np.full(len(a), -1, dtype=int)
    for i, (j, d) in enumerate(zip(pc[:, 0].astype(int), sdir)):
        if d == "none" and shared:
            raise UserError("%s: samples carry no direction column, but %s has up and down rows "
                            "under the same job ids" % (path, summ.path))
        rows[i] = summ.find_row(int(j), None if d == "none" else d)
    return pc, rows


def read_manifest_spec(run_dir):
    """The [model] keys that the run's spec fixed, from manifest.json, or None when the
    manifest is missing or holds nothing recognisable (the title then names no values)."""
    m = read_manifest(run_dir)
    if m is None:
        return None
    # sim and hbm record every key as run ("parameters") and the ones given ("given"):
    # the title names the given [model] keys
    given, params = m.get("given"), m.get("parameters")
    if m.get("command") in ("sim", "hbm") and isinstance(given, dict) and isinstance(params, dict) \
            and isinstance(params.get("model"), dict):
        return {k: str(v) for k, v in given.items() if k in params["model"]}
    texts, dicts = [], []

    def walk(o, key=None):
        if isinstance(o, dict):
            if key in ("model", "base") and all(not isinstance(v, (dict, list)) for v in o.values()):
                dicts.append(o)
            for k, v in o.items():
                walk(v, k)
        elif isinstance(o, list):
            for v in o:
                walk(v)
        elif isinstance(o, str) and "[" in o and "=" in o:
            texts.append(o)

    walk(m)
    for text in texts:
        cp = configparser.ConfigParser(interpolation=None, strict=False,
                                       inline_comment_prefixes=(";", "#"))
        cp.optionxform = str  # keys are case-sensitive (torque_Nm)
        try:
            cp.read_string(text)
        except configparser.Error:
            continue
        if cp.has_section("model") or cp.has_section("sweep"):
            return dict(cp.items("model")) if cp.has_section("model") else {}
    if dicts:
        return {k: str(v) for k, v in dicts[0].items()}
    return None


def fixed_text(run_dir, axes, where):
    """'at …' for a title: the values held fixed (spec [model] keys that are not axes, and
    the --where selections); empty when nothing is known."""
    parts = [value_text(k, v) for k, v in where]
    spec = read_manifest_spec(run_dir)
    if spec is not None:
        parts += [value_text(k, v) for k, v in sorted(spec.items()) if k not in axes]
        parts.append("others at defaults" if parts else "all other parameters at defaults")
    return ", ".join(parts)


def select_rows(summ, where):
    """Boolean mask of the rows matching every --where NAME=VALUE (numeric comparison with a
    relative tolerance, so 0.1 matches 0.1000000001)."""
    mask = np.ones(summ.n, dtype=bool)
    for name, value in where:
        if name == "direction":
            mask &= summ.directions() == value
            continue
        if name not in summ.axes:
            raise UserError("--where %s: not a swept axis of %s (axes: %s)"
                            % (name, summ.path, ", ".join(summ.axes) or "none"))
        col = summ.raw[name]
        v = to_float(value)
        if math.isfinite(v):
            x = np.array([to_float(c) for c in col])
            m = np.isclose(x, v, rtol=1e-9, atol=1e-12 * max(1.0, abs(v)))
        else:
            m = np.array([c == value for c in col])
        if not m.any():
            raise UserError("--where %s=%s: no job has that value (values: %s)"
                            % (name, value, ", ".join(sorted(set(col), key=lambda s: (to_float(s), s)))))
        mask &= m
    return mask


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

FORMATS = ["png", "svg", "pdf"]


class Out:
    """Where figures go and how big they are: every figure is exactly size × dpi pixels
    (no tight bounding box, so the tests can check the PNG header)."""

    # Tests set this to a function(fig, path), called with every figure once it is saved
    # (laid out), to check what the figure shows; None when plot.py runs as a program.
    inspect = None

    def __init__(self, args, run_dir):
        self.dir = args.out_dir or run_dir
        self.file = getattr(args, "output", None)
        ext = os.path.splitext(self.file)[1].lower().lstrip(".") if self.file else ""
        if args.format and ext in FORMATS and ext != args.format:
            raise UserError("-o %s: the name says %s, --format says %s" % (self.file, ext, args.format))
        # -o x.svg alone means SVG; otherwise --format, default PNG.
        self.fmt = args.format or (ext if ext in FORMATS else "png")
        self.dpi = args.dpi
        self.size = args.size
        self.written = []

    def path(self, stem):
        if self.file:
            return self.file
        return os.path.join(self.dir, "%s.%s" % (stem, self.fmt))

    def figure(self, nrows=1, ncols=1, **kw):
        plt = pyplot()
        fig, ax = plt.subplots(nrows, ncols, figsize=self.size, dpi=self.dpi, squeeze=False,
                               constrained_layout=True, **kw)
        return fig, ax

    def save(self, fig, stem):
        path = self.path(stem)
        d = os.path.dirname(path)
        if d and not os.path.isdir(d):
            try:
                os.makedirs(d)
            except OSError as e:
                raise UserError("%s: cannot create directory: %s" % (d, e))
        try:
            fig.savefig(path, dpi=self.dpi, format=self.fmt)
            if Out.inspect is not None:
                Out.inspect(fig, path)
        except OSError as e:
            raise UserError("%s: cannot write: %s" % (path, e))
        finally:
            pyplot().close(fig)
        self.written.append(path)


_plt = None


def pyplot():
    global _plt
    if _plt is None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "figure.titlesize": 10,
                             "legend.fontsize": 8})
        _plt = plt
    return _plt


BRANCH_STYLE = {"up": ("C0", "up (increasing)"), "down": ("C3", "down (decreasing)"),
                "none": ("k", None)}


def title_for(what, swept, fixed):
    t = "%s vs %s" % (what, swept)
    return t + ("\n" + fixed if fixed else "")


def groups_of(summ, mask, axis, ignore=()):
    """Split the selected rows by the values of the axes other than `axis` (one group per
    combination); returns [(description, row mask)]."""
    others = [a for a in summ.axes if a != axis and a not in ignore]
    keys = {}
    for i in np.nonzero(mask)[0]:
        key = tuple(summ.raw[a][i] for a in others)
        keys.setdefault(key, []).append(i)
    out = []
    for key in sorted(keys, key=lambda k: [(to_float(v), v) for v in k]):
        m = np.zeros(summ.n, dtype=bool)
        m[keys[key]] = True
        desc = ", ".join(value_text(a, v) for a, v in zip(others, key))
        out.append((desc, m))
    return out


def pick_axis(summ, args):
    if not summ.axes:
        raise UserError("%s: no swept axis (no columns between 'job' and 'status'): a `gearsweep "
                        "run` directory is needed for this figure" % summ.path)
    axis = args.axis or summ.axes[0]
    if axis not in summ.axes:
        raise UserError("--axis %s: not a swept axis of %s (axes: %s)" % (axis, summ.path, ", ".join(summ.axes)))
    return axis


def set_axis_ticks(ax, cats, which="x"):
    if cats is not None:
        pos = list(range(len(cats)))
        if which == "x":
            ax.set_xticks(pos)
            ax.set_xticklabels(cats)
        else:
            ax.set_yticks(pos)
            ax.set_yticklabels(cats)


MAX_PANELS = 12


LYAP_COLUMNS = ("lyap_1", "lyap_1_err", "dynamics")
# background of each `dynamics` verdict (periodic: none)
DYNAMICS_SHADE = {"quasiperiodic": ("#7fbf7f", "quasi-periodic"), "chaotic": ("#f4a582", "chaotic"),
                  "undetermined": ("#bdbdbd", "undetermined")}


def shade_dynamics(axes, summ, rows, pos, half):
    """Shade each job's cell (halfway to its neighbours on the x axis) of every axes in
    `axes` by its `dynamics`; half: (ymin, ymax) in axes fraction (the branch's band)."""
    order = rows[np.argsort(pos[rows])]
    x = pos[order]
    edges = np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]]) if len(x) > 1 else np.array([x[0] - .5, x[0] + .5])
    for k, i in enumerate(order):
        shade = DYNAMICS_SHADE.get(summ.raw["dynamics"][i])
        if shade is None:
            continue
        for ax in axes:
            ax.axvspan(edges[k], edges[k + 1], ymin=half[0], ymax=half[1], color=shade[0], alpha=0.45, lw=0,
                       zorder=0, gid="dynamics_" + summ.raw["dynamics"][i])


def draw_lyapunov(ax_diagram, ax, summ, gmask, pos, dirs):
    """The λ₁ panel under a diagram: λ₁ ± lyap_1_err of each branch, the zero line, and
    both panels' backgrounds shaded by `dynamics`."""
    lam, err = summ.num("lyap_1"), summ.num("lyap_1_err")
    branches = [d for d in ("up", "down", "none") if (gmask & (dirs == d)).any()]
    for d in branches:
        rows = np.nonzero(gmask & (dirs == d))[0]
        half = (0.5, 1.0) if d == "up" and len(branches) > 1 else (0.0, 0.5) if d == "down" and len(branches) > 1 \
            else (0.0, 1.0)
        shade_dynamics((ax_diagram, ax), summ, rows, pos, half)
        colour, name = BRANCH_STYLE[d]
        ok = rows[np.isfinite(lam[rows])]
        ax.errorbar(pos[ok], lam[ok], yerr=np.where(np.isfinite(err[ok]), err[ok], 0), fmt="o", ms=2, lw=0.6,
                    color=colour, label=name, gid="lyap_1_" + d)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("λ₁ [1/s]")
    ax.grid(True, lw=0.3, alpha=0.5)
    from matplotlib.patches import Patch
    verdicts = [summ.raw["dynamics"][i] for i in np.nonzero(gmask)[0]]
    present = [k for k in DYNAMICS_SHADE if k in verdicts]
    if present:
        # periodic jobs are the unshaded background; with both branches each has its half
        handles = ([Patch(facecolor="white", edgecolor="0.6", lw=0.6, label="periodic")] if "periodic" in verdicts
                   else []) + [Patch(color=DYNAMICS_SHADE[k][0], alpha=0.45, label=DYNAMICS_SHADE[k][1]) for k in present]
        halves = "; upper half: up branch, lower half: down branch" if len(branches) > 1 else ""
        # headroom above the exponents, so that the legend's band hides none of them
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.6 * (hi - lo))
        ax.legend(handles=handles, loc="upper left", fontsize=7, ncol=len(handles),
                  title="dynamics (background%s)" % halves, title_fontsize=7)


# Markers of the bifurcations a `shoot` directory located (bifurcations.csv `kind`).
BIF_MARK = {"fold": ("s", "C2", "F"), "pd": ("D", "C3", "PD"), "ns": ("^", "C4", "NS"),
            "graze": ("v", "C1", "G"), "bp": ("o", "C5", "BP")}


def shoot_coord(states, coord):
    """A coordinate of shoot's stroboscopic states (rows of 10, SI), shown units; δ_y at
    phase 0 is y_p − y_g + x (e(t) vanishes at whole mesh periods, MODEL.md §3, §5)."""
    scale, _ = coord_scale(coord)
    if coord == "delta_y":
        return (states[:, 0] - states[:, 2] + states[:, 4]) * scale
    if coord not in gsresult.STATES:
        raise UserError("--branches: %s is not a state a shoot directory keeps (%s, delta_y)"
                        % (coord, " ".join(gsresult.STATES)))
    return states[:, gsresult.STATES.index(coord)] * scale


MAX_LABELLED_PER_KIND = 12


def draw_branches(ax, shoot_dir, axis, coord, where=()):
    """The branches of `gearsweep shoot -o SHOOTDIR` over a diagram: each branch's
    stroboscopic points (p curves for period p) against the parameter, solid where the orbit
    is stable (max |μ| < 1) and dashed where not; its located bifurcations marked and
    labelled with their parameter.  Returns the kinds of bifurcation marked."""
    try:
        d = gsresult.read_shoot(shoot_dir)
    except (OSError, ValueError, UnicodeDecodeError, IndexError) as e:
        raise UserError("--branches %s: not a readable `gearsweep shoot` directory (%s)" % (shoot_dir, e))
    if d["param"] != axis:
        raise UserError("--branches %s: its branches are in %s, the diagram's axis is %s"
                        % (shoot_dir, d["param"], axis))
    if d["slices"]:
        raise UserError("--branches %s: a two-parameter run (curve_param): draw it with `plot.py curves`" % shoot_dir)
    pc = d["poincare"]
    if pc.ndim != 2 or pc.shape[1] != 14:
        raise UserError("--branches %s: poincare.npy has %s columns, not 14" % (shoot_dir, pc.shape[1:]))
    stable = {}
    for r in d["branch"]:
        stable[(int(r["branch"]), int(r["point"]))] = r["stable"] == "1"
    dup = set(int(r["branch"]) for r in d["branches"] if r["duplicate"] == "1")
    drawn = 0
    for b in sorted(set(pc[:, 0].astype(int))):
        if b in dup:
            continue
        rows = pc[pc[:, 0] == b]
        colour = "C%d" % (drawn % 10 if drawn % 10 not in (3, 1) else (drawn + 5) % 10)
        for k in sorted(set(rows[:, 2].astype(int))):
            rk = rows[rows[:, 2] == k]
            x, y = rk[:, 3], shoot_coord(rk[:, 4:14], coord)
            st = np.array([stable.get((b, int(i)), False) for i in rk[:, 1]])
            # runs of one stability, each drawn to the next point so that the line is unbroken
            start = 0
            for i in range(1, len(x) + 1):
                if i == len(x) or st[i] != st[start]:
                    j = min(i + 1, len(x))
                    ax.plot(x[start:j], y[start:j], "-" if st[start] else "--", color=colour, lw=1.4,
                            label=None, zorder=3, gid="branch-stable" if st[start] else "branch-unstable")
                    start = i
        drawn += 1
    n_marked, kinds = 0, set()
    shown = [r for r in d["bifurcations"] if int(r["branch"]) not in dup and r["kind"] in BIF_MARK and r[axis]]
    # grazings come by the dozen where a branch gains contact after contact, and folds and
    # doublings where an unstable branch winds through a chaotic range: a kind with more
    # than MAX_LABELLED_PER_KIND points is marked without their parameters, so that the
    # other labels stay readable
    count = collections.Counter(r["kind"] for r in shown)
    labelled = set(k for k, n in count.items() if n <= MAX_LABELLED_PER_KIND)
    for r in shown:
        marker, colour, short = BIF_MARK[r["kind"]]
        lam = float(r[axis])
        yv = shoot_coord(np.array([[float(r.get(c + "_um", "nan") or "nan") * 1e-6 for c in ("y_p", "z_p", "y_g")]
                                   + [0.0] + [float(r.get("x_um", "nan") or "nan") * 1e-6] + [0.0] * 5]), coord)[0] \
            if coord in ("y_p", "z_p", "y_g", "x", "delta_y") else None
        if yv is None or not math.isfinite(yv):
            continue
        ax.plot([lam], [yv], marker, color=colour, ms=6, mec="k", mew=0.6, zorder=5, gid="branch-marker")
        kinds.add(r["kind"])
        if r["kind"] not in labelled:
            continue
        # labels of neighbouring points alternate above and below
        ax.annotate("%s %.6g" % (short, lam), (lam, yv), xytext=(3, 4 if n_marked % 2 == 0 else -9),
                    textcoords="offset points", fontsize=6, color=colour, zorder=6, gid="branch-bifurcation")
        n_marked += 1
    return kinds


def branch_legend(kinds):
    """Legend entries for the branch overlay: the line styles and the markers of kinds."""
    from matplotlib.lines import Line2D
    h = [Line2D([], [], color="k", ls="-", label="stable orbit (shooting)"),
         Line2D([], [], color="k", ls="--", label="unstable orbit")]
    h += [Line2D([], [], ls="", marker=m, color=c, mec="k", label={"F": "fold", "PD": "period doubling",
                                                                      "NS": "Neimark–Sacker", "G": "grazing",
                                                                      "BP": "branch point"}[t])
          for k, (m, c, t) in BIF_MARK.items() if k in kinds]
    return h


# the map under the curves: the `dynamics` verdict of each job (periodic unshaded)
DYNAMICS_MAP = [("periodic", "#ffffff"), ("quasiperiodic", "#7fbf7f"), ("chaotic", "#f4a582"),
                ("undetermined", "#bdbdbd"), ("failed", "#000000")]


def plot_curves(shoot_dir, args, out):
    """Bifurcation curves in two parameters (`gearsweep shoot` with curve_param): each
    curve of bifurcation_curves.csv through its points in order, coloured by its kind, each
    slice's continuation a thin line over the range its branches covered; with --map RUNDIR
    over the map of that sweep's `dynamics` (a grid of the same two axes)."""
    try:
        d = gsresult.read_shoot(shoot_dir)
    except (OSError, ValueError, UnicodeDecodeError, IndexError) as e:
        raise UserError("%s: not a readable `gearsweep shoot` directory (%s)" % (shoot_dir, e))
    if d["curves"] is None:
        raise UserError("%s: no bifurcation_curves.csv (a shoot run with curve_param)" % shoot_dir)
    p1, p2 = d["param"], d["curve_param"]
    fig, axs = out.figure(1, 1)
    ax = axs[0][0]
    handles = []
    from matplotlib.patches import Patch
    from matplotlib.lines import Line2D
    if args.map:
        summ = Summary(os.path.join(args.map, "summary.csv"))
        for a in (p1, p2):
            if a not in summ.axes:
                raise UserError("--map %s: no axis %s (its axes: %s)" % (args.map, a, ", ".join(summ.axes)))
        if not summ.has("dynamics"):
            raise UserError("--map %s: no dynamics column (run the sweep with lyapunov ≥ 1)" % args.map)
        xs = np.array([to_float(v) for v in summ.raw[p1]])
        ys = np.array([to_float(v) for v in summ.raw[p2]])
        ux, uy = np.unique(xs), np.unique(ys)
        names = [n for n, _ in DYNAMICS_MAP]
        Z = np.full((len(uy), len(ux)), np.nan)
        for i in range(summ.n):
            if summ.directions()[i] == "down":
                continue  # the up branch's verdict (the lower one of a continuation = both sweep is alike)
            v = summ.raw["dynamics"][i] if summ.ok[i] else "failed"
            Z[np.searchsorted(uy, ys[i]), np.searchsorted(ux, xs[i])] = names.index(v) if v in names else 3
        from matplotlib.colors import ListedColormap, BoundaryNorm
        cmap = ListedColormap([c for _, c in DYNAMICS_MAP])
        norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
        xe, _ = cell_edges(ux)
        ye, _ = cell_edges(uy)
        ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z), cmap=cmap, norm=norm, shading="flat", zorder=0)
        present = sorted(set(int(z) for z in Z[np.isfinite(Z)]))
        handles += [Patch(facecolor=DYNAMICS_MAP[j][1], edgecolor="0.5", label=DYNAMICS_MAP[j][0]) for j in present]
    kinds = {"pd": ("C3", "period doubling"), "fold": ("C2", "fold"), "ns": ("C4", "Neimark–Sacker"),
             "graze": ("C1", "grazing")}
    styles = {1: "-", 2: "--", 4: ":", 8: "-."}
    curves = {}
    for r in d["curves"]:
        curves.setdefault(int(r["curve"]), []).append(r)
    seen = set()
    for c, rows in sorted(curves.items()):
        kind = rows[0]["kind"]
        colour, text = kinds.get(kind, ("k", kind))
        per = int(rows[0]["period"])
        x = [float(r[p1]) for r in rows]
        y = [float(r[p2]) for r in rows]
        if rows[0]["closed"] == "1":
            x.append(x[0]), y.append(y[0])
        ax.plot(x, y, styles.get(per, "-"), color=colour, lw=1.4, marker="." if len(x) < 3 else None, ms=4, zorder=3,
                gid="curve")
        if (kind, per) not in seen:
            seen.add((kind, per))
            handles.append(Line2D([], [], color=colour, ls=styles.get(per, "-"), label="%s, period %d" % (text, per)))
    # each slice's continuation as a thin line over the range of the parameter its branches
    # covered: a curve that stops where its slice's line stops ended with the branch (a
    # point budget, a failed corrector), not with the bifurcation
    span = {}
    for r in d["branch"]:
        v, lam = float(r[p2]), float(r[p1])
        lo, hi = span.get(v, (lam, lam))
        span[v] = (min(lo, lam), max(hi, lam))
    for v, (lo, hi) in sorted(span.items()):
        ax.plot([lo, hi], [v, v], color="0.3", lw=0.6, alpha=0.8, zorder=2, gid="slice-coverage")
    if span:
        handles.append(Line2D([], [], color="0.3", lw=0.6, label="each slice's continuation"))
    ax.set_xlabel(label(p1))
    ax.set_ylabel(label(p2))
    ax.grid(True, lw=0.3, alpha=0.5)
    if handles:
        # beside the axes: over the map it would hide cells
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0, fontsize=7)
    fig.suptitle("Bifurcation curves in %s and %s%s" % (NAMES.get(p1, p1), NAMES.get(p2, p2),
                                                        " over the map of the sweep's dynamics" if args.map else ""))
    out.save(fig, "curves")


def plot_bifurcation(run_dir, summ, args, out):
    axis = pick_axis(summ, args)
    coord = args.coord
    if coord not in COORDS:
        raise UserError("--coord %s: unknown (one of %s)" % (coord, ", ".join(COORDS)))
    pc, rows = load_poincare(run_dir, summ)
    mask = select_rows(summ, args.where) & summ.ok
    groups = groups_of(summ, mask, axis)
    if not groups:
        raise UserError("%s: no successful job to draw (after --where)" % summ.path)
    if len(groups) > MAX_PANELS:
        raise UserError("%d combinations of the other axes (%s): choose some with --where NAME=VALUE"
                        % (len(groups), ", ".join(a for a in summ.axes if a != axis)))
    pos, cats = axis_positions(summ.raw[axis])
    scale, _ = coord_scale(coord)
    yv = pc[:, PC_COLS.index(coord)] * scale
    dirs = summ.directions()
    lyap = getattr(args, "lyapunov", False)
    if lyap:
        missing = [c for c in LYAP_COLUMNS if not summ.has(c)]
        if missing:
            raise UserError("%s: --lyapunov needs the columns %s (run the sweep with lyapunov = 1 or more)"
                            % (summ.path, ", ".join(missing)))
        fig, axs2 = out.figure(2 * len(groups), 1, sharex=True, gridspec_kw={"height_ratios": [3, 1] * len(groups)})
        axs = axs2[0::2]
    else:
        fig, axs = out.figure(len(groups), 1, sharex=True)
    drawn = 0
    for gi, (desc, gmask) in enumerate(groups):
        ax = axs[gi][0]
        if lyap:
            draw_lyapunov(ax, axs2[2 * gi + 1][0], summ, gmask, pos, dirs)
        inside = (rows >= 0) & gmask[np.maximum(rows, 0)]
        for d in ("up", "down", "none"):
            sel = inside & (dirs[np.maximum(rows, 0)] == d)
            if not sel.any():
                continue
            colour, name = BRANCH_STYLE[d]
            # The up branch is drawn larger and underneath, so that where the branches coincide
            # each down dot sits inside an up dot and both colours stay visible.
            size = args.dot_size * (2.5 if d == "up" else 1.0)
            ax.scatter(pos[rows[sel]], yv[sel], s=size, c=colour, marker="o",
                       linewidths=0, label=name, rasterized=True, alpha=0.7 if d != "none" else 1.0)
            drawn += int(sel.sum())
        if desc:
            ax.set_title(desc, loc="left", fontsize=8)
        ax.set_ylabel(ts_label(coord, len(groups)))
        ax.grid(True, lw=0.3, alpha=0.5)
        extra = []
        if getattr(args, "branches", None):
            extra = branch_legend(draw_branches(ax, args.branches, axis, coord))
        h, names = ax.get_legend_handles_labels()
        if h or extra:
            # the dots' entries as markers of a readable size of their own (a markerscale
            # would blow up the branch markers beside them too)
            from matplotlib.lines import Line2D
            dots = [Line2D([], [], ls="", marker="o", ms=5, label=n,
                           color=x.get_facecolor()[0] if hasattr(x, "get_facecolor") else x.get_color())
                    for x, n in zip(h, names)]
            ax.legend(handles=dots + extra, loc="best", title="continuation" if h else None, fontsize=7)
    if drawn == 0:
        pyplot().close(fig)
        raise UserError("%s: no Poincaré sample belongs to the selected jobs" % os.path.join(run_dir, "poincare.npy"))
    bottom = axs2 if lyap else axs
    bottom[-1][0].set_xlabel(label(axis))
    set_axis_ticks(bottom[-1][0], cats)
    fig.align_ylabels([a[0] for a in bottom])
    fixed = fixed_text(run_dir, summ.axes, args.where)
    # the floating axial pair's note, unless the run holds the bearing clearance at 0
    b_b = (read_manifest_spec(run_dir) or {}).get("bearing_clearance_um")
    no_clearance = b_b is not None and to_float(b_b) == 0 and "bearing_clearance_um" not in summ.axes
    if coord in ("z_p", "z_g") and not no_clearance:
        fixed = (fixed + "\n" if fixed else "") + ("with bearing clearance the axial pair floats: its position "
                                                   "depends on the start state (README, the model §6)")
    fig.suptitle(title_for("Bifurcation diagram: Poincaré samples of %s" % coord, NAMES.get(axis, axis), fixed))
    out.save(fig, "bifurcation_%s" % coord)


def parse_obs_list(summ, obs, stat):
    """[(column, y label)] of --obs: an observable of MODEL.md §8 (with --stat) or any
    numeric summary column (force_ratio, f_dom_order, transient_s, steps, …)."""
    cols = []
    for o in obs:
        if o in OBS:
            col = "%s_%s_um" % (o, stat)
            text = "%s %s [μm]" % (o, stat)  # short: several panels share the height
        elif summ.has(o):
            col = o
            unit = unit_of(o)
            text = SHORT_NAMES.get(o, o) + (" [%s]" % unit if unit else "")
        else:
            raise UserError("--obs %s: neither an observable (%s) nor a column of %s"
                            % (o, ", ".join(OBS), summ.path))
        if not summ.has(col):
            raise UserError("%s: no column '%s'" % (summ.path, col))
        cols.append((col, text))
    return cols


def plot_amplitude(run_dir, summ, args, out):
    """One panel per observable (radial and axial differ by an order of magnitude), one line
    per combination of the other axes, the down branch dashed."""
    axis = pick_axis(summ, args)
    cols = parse_obs_list(summ, args.obs, args.stat)
    # Failed jobs stay in as NaN so that their lines show a gap rather than bridge it.
    mask = select_rows(summ, args.where)
    if not (mask & summ.ok).any():
        raise UserError("%s: no successful job to draw (after --where)" % summ.path)
    groups = groups_of(summ, mask, axis)
    if len(groups) > MAX_PANELS:
        raise UserError("%d combinations of the other axes: choose some with --where NAME=VALUE" % len(groups))
    pos, cats = axis_positions(summ.raw[axis])
    dirs = summ.dirs
    fig, axs = out.figure(len(cols), 1, sharex=True)
    styles = {"up": "-", "down": "--", "none": "-"}
    for ci, (col, text) in enumerate(cols):
        ax = axs[ci][0]
        y = summ.num(col)
        y[~summ.ok] = np.nan
        for gi, (desc, gmask) in enumerate(groups):
            for d in ("up", "down", "none"):
                sel = gmask & (dirs == d)
                if not sel.any():
                    continue
                order = np.argsort(pos[sel], kind="stable")
                parts = ([desc] if desc else []) + ([BRANCH_STYLE[d][1]] if d != "none" else [])
                # One line set: the branches in the bifurcation diagram's colours; several:
                # a colour per set, the down branch dashed.
                colour = BRANCH_STYLE[d][0] if len(groups) == 1 and d != "none" else "C%d" % (gi % 10)
                ax.plot(pos[sel][order], y[sel][order], styles[d], marker="." if sel.sum() < 200 else None,
                        ms=3, lw=1, color=colour, label=", ".join(parts) or None)
        ax.set_ylabel(text)
        ax.grid(True, lw=0.3, alpha=0.5)
        if ci == 0 and ax.get_legend_handles_labels()[1]:
            ax.legend(loc="best")
    axs[-1][0].set_xlabel(label(axis))
    set_axis_ticks(axs[-1][0], cats)
    what = "%s of %s" % (STAT_NAMES.get(args.stat, args.stat).capitalize(), ", ".join(args.obs))
    fixed = fixed_text(run_dir, summ.axes, args.where)
    if args.stat in ("mean", "min", "max") and any(o in ("z_p", "z_g") for o in args.obs):
        fixed = (fixed + "\n" if fixed else "") + "axial mean/min/max depend on the start state (README, the model §6)"
    fig.suptitle(title_for(what, NAMES.get(axis, axis), fixed))
    out.save(fig, "amplitude_%s_%s" % (args.stat, "_".join(args.obs)))


# --- one job -----------------------------------------------------------------------------

class JobData:
    """One job's time history, its spectrum source and its Poincaré points.  A sim directory
    has one job (timeseries.npy); a run directory keeps timeseries_<job>.npy or, with
    continuation = both, timeseries_<job>_up.npy / _down.npy."""

    def __init__(self, run_dir, summ, args):
        self.run_dir = run_dir
        self.summ = summ
        direction = getattr(args, "direction", None)
        sim_ts = os.path.join(run_dir, "timeseries.npy")
        # --where direction=… names the branch as --direction does; --where on an axis
        # picks the kept job with that value (or checks that --job has it).
        where = list(getattr(args, "where", None) or [])
        for k, v in where:
            if k != "direction":
                continue
            if v not in ("up", "down"):
                raise UserError("--where direction=%s: the branch is up or down" % v)
            if direction is not None and direction != v:
                raise UserError("--where direction=%s contradicts --direction %s" % (v, direction))
            direction = v
        on_axes = [(k, v) for k, v in where if k != "direction"]
        match = select_rows(summ, on_axes) if on_axes else None
        job = args.job
        if job is None and match is not None and not os.path.isfile(sim_ts):
            cands = sorted(set(j for j, d in kept_series(run_dir)
                               if (direction is None or d in (direction, None))
                               and summ.find_row(j, d) >= 0 and match[summ.find_row(j, d)]))
            if len(cands) != 1:
                raise UserError("--where %s: %s kept time histor%s match (kept: %s); choose with --job N"
                                % (" ".join("%s=%s" % kv for kv in where), len(cands) or "no",
                                   "y does" if len(cands) == 1 else "ies",
                                   series_list(kept_series(run_dir)) or "none"))
            job = cands[0]
        if job is None:
            if not os.path.isfile(sim_ts):
                have = kept_series(run_dir)
                if have:
                    raise UserError("%s: a run directory: choose the job with --job N (time series kept for: %s)"
                                    % (run_dir, series_list(have)))
                need_file(sim_ts, "the time history `gearsweep sim` writes")
            self.job, self.direction, path = int(summ.job[0]), None, sim_ts
            self.label, self.sim_fixed = sim_label(run_dir, summ.axes)
            self.from_run = False
        else:
            self.job = job
            if self.job not in summ.job:
                raise UserError("--job %d: no such job in %s (jobs %d–%d)"
                                % (self.job, summ.path, summ.job.min(), summ.job.max()))
            have = kept_series(run_dir)
            mine = [(j, d) for j, d in have if j == self.job and (direction is None or d in (direction, None))]
            if not mine and summ.n == 1 and os.path.isfile(sim_ts):
                path, self.direction = sim_ts, None
            elif not mine:
                want = "timeseries_%d%s.npy" % (self.job, "_" + direction if direction else "")
                raise UserError("%s: no such file: job %d's time history was not kept (keep_timeseries in "
                                "[output]; kept: %s)" % (os.path.join(run_dir, want), self.job,
                                                         series_list(have) or "none"))
            else:
                # Prefer the up branch when both were kept and --direction does not say.
                mine.sort(key=lambda jd: {None: 0, "up": 1, "down": 2}[jd[1]])
                self.direction = mine[0][1] or direction
                path = series_path(run_dir, self.job, mine[0][1])
            self.label = "job %d" % self.job
            self.from_run = True
        self.ts = load_npy(path, "t, 10 states, delta_y, F_y", len(TS_COLS))
        if self.ts.shape[0] < 4:
            raise UserError("%s: %d samples, too few to draw" % (path, self.ts.shape[0]))
        self.row = summ.find_row(self.job, self.direction)
        if self.row < 0:
            raise UserError("%s: no row for job %d %s" % (summ.path, self.job, self.direction or ""))
        if match is not None and not match[self.row]:
            raise UserError("--where %s: job %d has %s" % (" ".join("%s=%s" % kv for kv in on_axes), self.job,
                                                           ", ".join("%s = %s" % (k, summ.raw[k][self.row])
                                                                     for k, _ in on_axes)))
        self.axis_desc = ", ".join(value_text(a, summ.raw[a][self.row]) for a in summ.axes)
        if summ.dirs[self.row] != "none":
            self.axis_desc += " (%s)" % summ.dirs[self.row]
        self.f_mesh = self._mesh_frequency(args)
        self.spectrum_csv = None if self.from_run else os.path.join(run_dir, "spectrum.csv")

    def stem(self):
        if not self.from_run:
            return ""
        d = self.summ.dirs[self.row]
        return "job%d_%s" % (self.job, d + "_" if d != "none" else "")

    def _param(self, key, default):
        if key in self.summ.axes:
            v = to_float(self.summ.raw[key][self.row])
            if math.isfinite(v):
                return v, "axis"
        spec = read_manifest_spec(self.run_dir)
        if spec and key in spec and math.isfinite(to_float(spec[key])):
            return to_float(spec[key]), "spec"
        return default, "default"

    def _mesh_frequency(self, args):
        """ω_m/2π = z_p n / 60 (MODEL.md §2): from --f-mesh, the sim's spectrum.csv (freq / order),
        or the job's speed and tooth count (axis, manifest, or the §7 default)."""
        if args.f_mesh:
            return args.f_mesh
        spec_csv = os.path.join(self.run_dir, "spectrum.csv")
        if not self.from_run and os.path.isfile(spec_csv):
            try:
                for row in gsresult.read_csv(spec_csv):
                    fr, od = to_float(row.get("freq_hz")), to_float(row.get("order"))
                    if od > 0 and fr > 0:
                        return fr / od
            except (OSError, csv.Error, UnicodeDecodeError):
                pass
        n, _ = self._param("speed_rpm", DEFAULT_SPEED_RPM)
        z, _ = self._param("teeth_pinion", DEFAULT_TEETH_PINION)
        return z * n / 60.0

    def poincare(self, args):
        """(points of the job's stroboscopic map as rows in PC_COLS order, description)."""
        pc_path = os.path.join(self.run_dir, "poincare.npy")
        if self.from_run and os.path.isfile(pc_path):
            pc, rows = load_poincare(self.run_dir, self.summ)
            return pc[rows == self.row], "from poincare.npy"
        # A sim directory has none on disk: sample the window at whole mesh periods (phase
        # zero of e(t) and k_m(t), MODEL.md §3) by cubic Hermite interpolation between the
        # stored samples, which carry each displacement's velocity.
        period = 1.0 / self.f_mesh
        strobe = self.job_strobe() if args.strobe == "job" else args.strobe
        if strobe == "shaft":
            z, _ = self._param("teeth_pinion", DEFAULT_TEETH_PINION)
            period *= z
        t = self.ts[:, 0]
        k0, k1 = math.ceil(t[0] / period - 1e-9), math.floor(t[-1] / period + 1e-9)
        tk = np.arange(k0, k1 + 1) * period
        tk = tk[(tk >= t[0]) & (tk <= t[-1])]
        rows = np.zeros((tk.size, len(PC_COLS)))
        rows[:, 0] = self.job
        rows[:, 1] = np.arange(tk.size)
        rows[:, 2] = tk
        for ci in range(5):
            rows[:, 3 + ci] = hermite(t, self.ts[:, 1 + ci], self.ts[:, 6 + ci], tk)
            rows[:, 8 + ci] = np.interp(tk, t, self.ts[:, 6 + ci])
        rows[:, 13] = np.interp(tk, t, self.ts[:, 11])
        return rows, "every %s period (interpolated)" % strobe

    def job_strobe(self):
        """The job's stroboscope, as the engine takes it (run_poincare_period): the manifest's
        `poincare` key, auto (the default) meaning the shaft period where torque_fluct ≠ 0 (the
        excitations' common period) and the mesh period where it is 0."""
        m = read_manifest(self.run_dir) or {}
        params = m.get("parameters") if isinstance(m.get("parameters"), dict) else {}
        run = params.get("run") if isinstance(params.get("run"), dict) else {}
        model = params.get("model") if isinstance(params.get("model"), dict) else {}
        choice = run.get("poincare", "auto")
        if choice in ("mesh", "shaft"):
            return choice
        tau, _ = self._param("torque_fluct", to_float(model.get("torque_fluct", gsresult.param_default("torque_fluct"))))
        return "shaft" if tau != 0 else "mesh"


def kept_series(run_dir):
    """(job, direction or None) of every time history a run kept, ascending."""
    out = []
    for f in os.listdir(run_dir):
        if not (f.startswith("timeseries_") and f.endswith(".npy")):
            continue
        parts = f[11:-4].split("_")
        if parts[0].isdigit() and (len(parts) == 1 or (len(parts) == 2 and parts[1] in ("up", "down"))):
            out.append((int(parts[0]), parts[1] if len(parts) == 2 else None))
    return sorted(out, key=lambda jd: (jd[0], {None: 0, "up": 1, "down": 2}[jd[1]]))


def series_path(run_dir, job, direction):
    return os.path.join(run_dir, "timeseries_%d%s.npy" % (job, "_" + direction if direction else ""))


def series_list(have):
    return ", ".join("%d%s" % (j, " " + d if d else "") for j, d in have)


def hermite(t, y, v, tq):
    """Cubic Hermite interpolation of y (slopes v) at tq — accurate to the sampling's h⁴
    where linear interpolation would smear the Poincaré points by h²."""
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    h = t[i + 1] - t[i]
    s = (tq - t[i]) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * y[i] + h10 * h * v[i] + h01 * y[i + 1] + h11 * h * v[i + 1]


def sim_label(run_dir, axes=()):
    """(label, fixed values) of a sim directory, from its manifest.json (the job of a sweep
    it re-ran, the [model] keys it was given other than the sweep's axes, which the title
    names with the job); without a manifest the directory's name."""
    m = read_manifest(run_dir)
    if not m or m.get("command") != "sim":
        return "gearsweep sim %s" % os.path.basename(os.path.normpath(run_dir)), ""
    label = "gearsweep sim"
    if isinstance(m.get("job"), int):
        label += " of job %d%s" % (m["job"], " " + m["direction"] if isinstance(m.get("direction"), str) else "")
        if isinstance(m.get("spec_path"), str):
            label += " of " + m["spec_path"]
    return label, fixed_text(run_dir, list(axes), [])


def job_title(jd, what, run_dir, args, note=""):
    """What, which job (its axis values), an optional line `note`, the fixed values."""
    head = "%s — %s" % (what, jd.label)
    if jd.axis_desc:
        head += ": " + jd.axis_desc
    fixed = fixed_text(run_dir, jd.summ.axes, []) if jd.from_run else getattr(jd, "sim_fixed", "")
    return head + "".join("\n" + x for x in (note, fixed) if x)


def restrict(jd, args):
    """Keep the samples (and say which) inside --t-range; the whole window without it."""
    tr = getattr(args, "t_range", None)
    if tr is None:
        return ""
    t = jd.ts[:, 0]
    sel = (t >= tr[0]) & (t <= tr[1])
    if sel.sum() < 2:
        raise UserError("--t-range %g:%g: holds %d samples of the window %.6g–%.6g s"
                        % (tr[0], tr[1], sel.sum(), t[0], t[-1]))
    jd.ts = jd.ts[sel]
    return " (part of the window)"


# A time history longer than this many mesh periods is drawn over its last TIME_SPAN
# periods (a whole window of hundreds of periods is a solid band): --whole draws it all.
TIME_SPAN = 40


def last_periods(jd, args):
    """Without --t-range or --whole, keep the last TIME_SPAN mesh periods of the window;
    the title's note says which part is shown."""
    if getattr(args, "t_range", None) is not None or getattr(args, "whole", True):
        return ""
    t = jd.ts[:, 0]
    dt = (t[-1] - t[0]) / (len(t) - 1)
    window = (t[-1] - t[0] + dt) * jd.f_mesh  # mesh periods in the window (samples cover [from, to))
    if window <= TIME_SPAN * (1 + 1e-6):
        return ""
    jd.ts = jd.ts[t >= t[-1] + dt - TIME_SPAN / jd.f_mesh - 0.5 * dt]
    return ": the last %d of the window's %.4g mesh periods (--whole for all)" % (TIME_SPAN, window)


def ts_label(c, n_panels):
    """Y label of a time-series panel: the readable name, or just the symbol and unit when
    more than two panels share the figure's height (long labels would run into each other)."""
    if n_panels <= 2:
        return coord_label(c)
    return "%s [%s]" % (c, coord_scale(c)[1])


def plot_time(run_dir, summ, args, out):
    jd = JobData(run_dir, summ, args)
    part = restrict(jd, args) or last_periods(jd, args)
    coords = args.obs_ts
    for c in coords:
        if c not in TS_COLS[1:]:
            raise UserError("--obs %s: not a time-series column (%s)" % (c, ", ".join(TS_COLS[1:])))
    fig, axs = out.figure(len(coords), 1, sharex=True)
    t = jd.ts[:, 0]
    for i, c in enumerate(coords):
        ax = axs[i][0]
        scale, _ = coord_scale(c)
        ax.plot(t, jd.ts[:, TS_COLS.index(c)] * scale, lw=0.8, color="C%d" % i)
        ax.set_ylabel(ts_label(c, len(coords)))
        ax.grid(True, lw=0.3, alpha=0.5)
    axs[-1][0].set_xlabel("time t [s]")
    fig.align_ylabels([a[0] for a in axs])
    fig.suptitle(job_title(jd, "Time history", run_dir, args, "%.6g–%.6g s%s" % (t[0], t[-1], part)))
    out.save(fig, "time_%s" % jd.stem() + "_".join(coords))


def job_spectrum(jd, coords):
    """(orders, {coord: amplitude in display units}) — spectrum.csv when the sim wrote one,
    else the same one-sided amplitude spectrum (|X_0|/N, 2|X_j|/N, no window) as the engine's
    spectrum module, computed here from the time history."""
    if jd.spectrum_csv and os.path.isfile(jd.spectrum_csv) and all(c in OBS for c in coords):
        rows = gsresult.read_csv_table(jd.spectrum_csv)
        if not rows:
            raise UserError("%s: empty file" % jd.spectrum_csv)
        head = [h.strip() for h in rows[0]]
        need = ["freq_hz"] + ["%s_um" % c for c in coords]
        missing = [n for n in need if n not in head]
        if missing:
            raise UserError("%s: missing column(s) %s" % (jd.spectrum_csv, ", ".join(missing)))
        data = np.array([[to_float(v) for v in r] for r in rows[1:] if r], dtype=float)
        if data.size == 0:
            raise UserError("%s: no rows" % jd.spectrum_csv)
        freq = data[:, head.index("freq_hz")]
        return freq / jd.f_mesh, {c: data[:, head.index("%s_um" % c)] for c in coords}
    t = jd.ts[:, 0]
    n = len(t)
    dt = (t[-1] - t[0]) / (n - 1)
    freq = np.arange(n // 2 + 1) / (n * dt)
    amps = {}
    for c in coords:
        scale, _ = coord_scale(c)
        X = np.abs(np.fft.rfft(jd.ts[:, TS_COLS.index(c)] * scale)) / n
        X[1:] *= 2.0
        if n % 2 == 0:
            X[-1] /= 2.0
        amps[c] = X
    return freq / jd.f_mesh, amps


def plot_spectrum(run_dir, summ, args, out):
    jd = JobData(run_dir, summ, args)
    coords = args.obs_ts
    for c in coords:
        if c not in TS_COLS[1:]:
            raise UserError("--obs %s: not a time-series column (%s)" % (c, ", ".join(TS_COLS[1:])))
    orders, amps = job_spectrum(jd, coords)
    fig, axs = out.figure(len(coords), 1, sharex=True)
    keep = orders > 0  # the mean (line 0) is a static offset, not a vibration line
    top = min(args.max_order, orders[keep].max()) if keep.any() else args.max_order
    keep &= orders <= top * 1.0001  # lines past the axis must not set its height
    for i, c in enumerate(coords):
        ax = axs[i][0]
        _, unit = coord_scale(c)
        ax.vlines(orders[keep], 0, amps[c][keep], lw=0.8, color="C%d" % i)
        ax.set_ylabel(("%s amplitude [%s]" if len(coords) <= 2 else "%s [%s]") % (c, unit))
        ax.set_xlim(0, top)
        ax.set_ylim(bottom=0)
        ax.grid(True, lw=0.3, alpha=0.5)
        # Whole mesh orders are where the excitations of MODEL.md §3 put their lines.
        ax.set_xticks(np.arange(0, math.floor(top) + 1, max(1, int(round(top / 10)))))
    fig.align_ylabels([a[0] for a in axs])
    bottom = axs[-1][0]
    bottom.set_xlabel("frequency [mesh orders: f / f_mesh, f_mesh = %.4g Hz]" % jd.f_mesh)
    sec = axs[0][0].secondary_xaxis("top", functions=(lambda o: o * jd.f_mesh, lambda f: f / jd.f_mesh))
    sec.set_xlabel("frequency [Hz]")
    fig.suptitle(job_title(jd, "Amplitude spectrum", run_dir, args))
    out.save(fig, "spectrum_%s" % jd.stem() + "_".join(coords))


def plot_phase(run_dir, summ, args, out):
    jd = JobData(run_dir, summ, args)
    c = args.coord
    if c not in ["y_p", "z_p", "y_g", "z_g", "x"]:
        raise UserError("--coord %s: the phase portrait needs a displacement (y_p z_p y_g z_g x)" % c)
    v = "v_" + c
    part = restrict(jd, args)
    pts, how = jd.poincare(args)
    tr = getattr(args, "t_range", None)
    if tr is not None:
        # the window's points inside the range asked for (the samples end one sample
        # before the window does, so they cannot bound its last point)
        pts = pts[(pts[:, 2] >= tr[0] - 1e-12) & (pts[:, 2] <= tr[1] + 1e-12)]
    fig, axs = out.figure()
    ax = axs[0][0]
    sx, _ = coord_scale(c)
    sv, _ = coord_scale(v)
    ax.plot(jd.ts[:, TS_COLS.index(c)] * sx, jd.ts[:, TS_COLS.index(v)] * sv, lw=0.5, color="0.45",
            label="trajectory %.6g–%.6g s%s" % (jd.ts[0, 0], jd.ts[-1, 0], part))
    if len(pts):
        ax.scatter(pts[:, PC_COLS.index(c)] * sx, pts[:, PC_COLS.index(v)] * sv, s=14, c="C3", zorder=3,
                   label="%d Poincaré points, %s" % (len(pts), how))
    ax.set_xlabel(coord_label(c))
    ax.set_ylabel(coord_label(v))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="best")
    fig.suptitle(job_title(jd, "Phase portrait", run_dir, args))
    out.save(fig, "phase_%s%s" % (jd.stem(), c))



# --- harmonic balance --------------------------------------------------------------------

FRF_BIFURCATIONS = {"fold": ("s", "fold (turning point)"), "pd": ("o", "pd: period doubling"),
                    "ns": ("D", "ns: Neimark–Sacker")}


class FRF(Columns):
    """frf.csv of `gearsweep hbm -o DIR`: one row per continuation point, in the order of
    the curve (which may turn back at a fold).  Columns are read by name: the continuation
    parameter (the first column, or the manifest's hbm param), `<obs>_p2p_um`,
    `<obs>_mean_um`, `stable` (1/0, empty if not computed), `bifurcation` (fold, pd, ns or
    empty) and `bifurcation_at`; other columns are ignored."""

    def __init__(self, run_dir):
        self.path = need_file(os.path.join(run_dir, "frf.csv"), "the response curve `gearsweep hbm` writes")
        try:
            rows = [r for r in gsresult.read_csv_table(self.path) if r and any(c.strip() for c in r)]
        except (OSError, UnicodeDecodeError, csv.Error) as e:
            raise UserError("%s: cannot read: %s" % (self.path, e))
        if len(rows) < 2:
            raise UserError("%s: no points" % self.path)
        self.header = [h.strip() for h in rows[0]]
        for i, r in enumerate(rows[1:]):
            if len(r) != len(self.header):
                raise UserError("%s:%d: %d fields, the header has %d" % (self.path, i + 2, len(r), len(self.header)))
        self.raw = {h: [r[j].strip() for r in rows[1:]] for j, h in enumerate(self.header)}
        self.n = len(rows) - 1
        m = read_manifest(run_dir) or {}
        named = [v for k, v in walk_items(m) if k == "param" and isinstance(v, str)]
        self.param = next((p for p in named if p in self.raw), self.header[0])
        if not np.all(np.isfinite(self.num(self.param))):
            raise UserError("%s: column '%s' (the continuation parameter) is not numeric" % (self.path, self.param))

    def stability(self):
        """Per point: 'stable', 'unstable' or 'unknown' (no `stable` column, or empty)."""
        if "stable" not in self.raw:
            return np.array(["unknown"] * self.n)
        return np.array(["stable" if v == "1" else "unstable" if v == "0" else "unknown" for v in self.raw["stable"]])

    def bifurcations(self):
        """[(kind, parameter value, row)] of the points where the stability changes."""
        out = []
        if "bifurcation" not in self.raw:
            return out
        x = self.num(self.param)
        at = self.num("bifurcation_at") if "bifurcation_at" in self.raw else np.full(self.n, np.nan)
        for i, b in enumerate(self.raw["bifurcation"]):
            if b:
                out.append((b, at[i] if math.isfinite(at[i]) else x[i], i))
        return out


def walk_items(o):
    """Every (key, value) of a JSON object, nested ones included."""
    if isinstance(o, dict):
        for k, v in o.items():
            yield k, v
            yield from walk_items(v)
    elif isinstance(o, list):
        for v in o:
            yield from walk_items(v)


FRF_STYLE = {"stable": dict(ls="-", color="C0", label="stable"),
             "unstable": dict(ls="--", color="C3", label="unstable (Floquet |μ| > 1)"),
             "unknown": dict(ls=":", color="0.4", label="stability not computed")}


def plot_frf(run_dir, args, out):
    """The harmonic-balance response curve: one panel per observable against the
    continuation parameter, stable stretches solid, unstable dashed, and each change of
    stability marked and labelled with its kind and parameter value."""
    frf = FRF(run_dir)
    cols = []
    for o in args.obs:
        col = "%s_%s_um" % (o, args.stat) if o in OBS else o
        if not frf.has(col):
            raise UserError("--obs %s: %s has no column '%s'" % (o, frf.path, col))
        text = ("%s %s [μm]" % (o, args.stat)) if o in OBS else ("%s [%s]" % (o, unit_of(o)) if unit_of(o) else o)
        cols.append((col, text))
    x = frf.num(frf.param)
    stab = frf.stability()
    bifs = frf.bifurcations()
    fig, axs = out.figure(len(cols), 1, sharex=True)
    for ci, (col, text) in enumerate(cols):
        ax = axs[ci][0]
        y = frf.num(col)
        seen = set()
        i = 0
        while i < frf.n:  # runs of equal stability, each joined to the next point
            j = i
            while j + 1 < frf.n and stab[j + 1] == stab[i]:
                j += 1
            k = min(j + 1, frf.n - 1)
            st = dict(FRF_STYLE[stab[i]])
            if stab[i] in seen:
                st.pop("label")
            seen.add(stab[i])
            ax.plot(x[i:k + 1], y[i:k + 1], lw=1.2, marker="o" if frf.n == 1 else "." if frf.n < 60 else None,
                    ms=5 if frf.n == 1 else 3, **st)
            i = j + 1
        for kind in sorted(set(b for b, _, _ in bifs), key=lambda b: (b not in FRF_BIFURCATIONS, b)):
            pts = [frf_point(x, y, at, r) for b, at, r in bifs if b == kind]
            mk, name = FRF_BIFURCATIONS.get(kind, ("x", kind))
            ax.plot([p[0] for p in pts], [p[1] for p in pts], mk, ms=6, mfc="none", mec="k", ls="none", label=name)
        for _, at, _ in bifs:
            ax.axvline(at, color="0.5", lw=0.6, ls=":")
        ax.set_ylabel(text)
        ax.grid(True, lw=0.3, alpha=0.5)
        if ci == 0:  # beside the panel: inside it would cover the labels or the curve
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), borderaxespad=0, fontsize=7)
    top = axs[0][0]
    for kind, at, _ in bifs:
        top.annotate("%s %.5g" % (kind, at), xy=(at, 1), xycoords=("data", "axes fraction"), xytext=(2, -3),
                     textcoords="offset points", rotation=90, va="top", ha="left", fontsize=7, gid="bifurcation")
    axs[-1][0].set_xlabel(label(frf.param))
    what = "Harmonic balance: %s of %s" % (STAT_NAMES.get(args.stat, args.stat), ", ".join(args.obs))
    n_unst = int((stab == "unstable").sum())
    note = "%d point%s, %d unstable, %d change%s of stability" % (frf.n, "" if frf.n == 1 else "s", n_unst, len(bifs),
                                                               "" if len(bifs) == 1 else "s")
    fixed = fixed_text(run_dir, [frf.param], [])
    fig.suptitle(title_for(what, NAMES.get(frf.param, frf.param), note + ("; " + fixed if fixed else "")))
    out.save(fig, "frf_%s_%s" % (args.stat, "_".join(args.obs)))


def frf_point(x, y, at, row):
    """Where a change of stability at parameter `at` lies on the curve: on the straight
    piece between the point before `row` and `row` (the first point of the new stability)
    when `at` falls there, else at `row`."""
    if row > 0 and min(x[row - 1], x[row]) <= at <= max(x[row - 1], x[row]) and x[row] != x[row - 1]:
        f = (at - x[row - 1]) / (x[row] - x[row - 1])
        return at, y[row - 1] + f * (y[row] - y[row - 1])
    return x[row], y[row]


def is_hbm_dir(run_dir):
    return (not os.path.isfile(os.path.join(run_dir, "summary.csv"))
            and os.path.isfile(os.path.join(run_dir, "frf.csv")))


# --- two-parameter maps -------------------------------------------------------------------

def cell_edges(v):
    """Edges of the cells of the sorted distinct values v: halfway between neighbours
    (geometric halfway when the axis is log-spaced), the edge cells as wide as their one
    neighbour interval on both sides, so that every value sits in the middle of a full cell
    however unevenly the values are spaced."""
    if len(v) == 1:
        w = 0.05 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - w, v[0] + w]), False
    logsp = bool(np.all(v > 0) and len(v) > 2 and np.allclose(np.diff(np.log(v)), np.log(v[1] / v[0]), rtol=1e-6)
                 and not np.allclose(np.diff(v), v[1] - v[0], rtol=1e-6))
    w = np.log(v) if logsp else np.asarray(v, float)
    mid = (w[1:] + w[:-1]) / 2
    e = np.concatenate([[w[0] - (mid[0] - w[0])], mid, [w[-1] + (w[-1] - mid[-1])]])
    return (np.exp(e) if logsp else e), logsp


def period_categories(summ, idx):
    """The colour classes of the period map (`period` is 1–32 or `aperiodic`, empty
    when not determined): (the distinct periods found, ascending; a code per row: i < P for
    the i-th period, P aperiodic, P+1 not determined, P+2 failed job)."""
    per_raw = summ.raw["period"]
    good = [i for i in idx if summ.ok[i] and math.isfinite(to_float(per_raw[i])) and to_float(per_raw[i]) >= 1]
    numeric = sorted(set(int(to_float(per_raw[i])) for i in good))
    P = len(numeric)
    codes = np.full(summ.n, -1, dtype=int)
    for i in idx:
        p = per_raw[i].strip().lower()
        if not summ.ok[i]:
            codes[i] = P + 2
        elif i in good:
            codes[i] = numeric.index(int(to_float(p)))
        elif p.startswith("aperiodic") or p == "0":
            codes[i] = P
        else:
            codes[i] = P + 1
    return numeric, codes


# The dynamics map's classes after the periodic ones (by period), with their colours: the
# periods in shades of blue, the rest apart from them and from each other.
DYNAMICS_CLASSES = [("quasiperiodic", "#2ca02c"), ("chaotic", "#d62728"), ("undetermined", "0.8"),
                    ("failed", "#ff00ff")]
PERIOD_EXTRA = [("aperiodic", "k"), ("not determined", "0.85"), ("failed", "#ff00ff")]


def periodic_colours(n):
    """n shades of blue, dark to light (period 1 darkest), for the periodic classes."""
    cm = pyplot().get_cmap("Blues")
    return [cm(0.95 - 0.6 * j / max(n - 1, 1)) for j in range(n)]


def dynamics_categories(summ, idx):
    """The classes of the dynamics map: `periodic` by its period (a periodic row without a
    numeric period is 'periodic'), then quasiperiodic, chaotic, undetermined and failed jobs:
    (names, colours, a code per row)."""
    dyn, per = summ.raw["dynamics"], summ.raw["period"]
    periods = sorted(set(int(to_float(per[i])) for i in idx if summ.ok[i] and dyn[i] == "periodic"
                         and math.isfinite(to_float(per[i]))))
    loose = any(summ.ok[i] and dyn[i] == "periodic" and not math.isfinite(to_float(per[i])) for i in idx)
    names = ["period %d" % p for p in periods] + (["periodic"] if loose else [])
    colours = periodic_colours(len(names)) + [c for _, c in DYNAMICS_CLASSES]
    names += [n for n, _ in DYNAMICS_CLASSES]
    codes = np.full(summ.n, -1, dtype=int)
    for i in idx:
        if not summ.ok[i]:
            codes[i] = names.index("failed")
        elif dyn[i] == "periodic":
            p = to_float(per[i])
            codes[i] = names.index("period %d" % int(p)) if math.isfinite(p) else names.index("periodic")
        elif dyn[i] in ("quasiperiodic", "chaotic"):
            codes[i] = names.index(dyn[i])
        else:
            codes[i] = names.index("undetermined")
    return names, colours, codes


SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
# summary.csv's columns other than <obs>_<stat>_um, the axes and λ: label and unit
COLUMN_LABELS = {"force_ratio": ("mesh force ratio max F_y / (T_at/r_p)", ""),
                 "f_dom_order": ("dominant line of y_p", "mesh orders"),
                 "transient_s": ("transient integrated", "s"), "steps": ("solver steps", ""),
                 "rhs_evals": ("right-hand-side evaluations", "")}
# columns that hold text: mapped by class (dynamics, period) or not at all
TEXT_COLUMNS = ("status", "regime", "direction", "message")


def lambda_symbol(k):
    return "λ" + str(k).translate(SUBSCRIPTS)


def column_label(col):
    """The label of a summary column with its own unit: '<obs> <stat> [μm]', 'λ₁ [1/s]', …"""
    for o in OBS:
        for st in STATS:
            if col == "%s_%s_um" % (o, st):
                return "%s %s [μm]" % (NAMES.get(o, o), STAT_NAMES[st])
    if col.startswith("lyap_"):
        rest = col[5:]
        if rest.endswith("_err") and rest[:-4].isdigit():
            return "standard error of %s [1/s]" % lambda_symbol(int(rest[:-4]))
        if rest.isdigit():
            return "%s [1/s]" % lambda_symbol(int(rest))
    if col in COLUMN_LABELS:
        text, unit = COLUMN_LABELS[col]
        return "%s [%s]" % (text, unit) if unit else text
    return label(col)


def map_column(summ, args):
    """The column --coord (with --stat for an observable) names: an observable's
    <obs>_<stat>_um, or any column of summary.csv; a text column other than dynamics and
    period, or one without a number among the mapped jobs, cannot be mapped."""
    col = "%s_%s_um" % (args.coord, args.stat) if args.coord in OBS else args.coord
    if not summ.has(col):
        raise UserError("%s: no column '%s' (--coord/--stat: an observable of %s, or a column of summary.csv: %s)"
                        % (summ.path, col, " ".join(OBS), ", ".join(summ.header)))
    if col in TEXT_COLUMNS or col in summ.axes or col == "job":
        raise UserError("--coord %s: %s cannot be mapped (a map shows a result of each job: an observable, "
                        "lyap_1, force_ratio, …, or the classes of dynamics or period)"
                        % (args.coord, "a swept axis" if col in summ.axes else "text"))
    return col


def draw_cells(ax, grid, xs, ys, xcats, ycats, ix, iy, xpos, ypos, z, kw):
    """One panel of a map: the cells of a grid (bounded mid-way between values), or squares
    at the points of a sweep that is not one."""
    if grid:
        Z = np.full((len(ys), len(xs)), np.nan)
        Z[iy, ix] = z
        xe, xlog = cell_edges(xs) if xcats is None else (np.arange(len(xs) + 1) - 0.5, False)
        ye, ylog = cell_edges(ys) if ycats is None else (np.arange(len(ys) + 1) - 0.5, False)
        m = ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z), shading="flat", **kw)
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        if xlog:
            ax.set_xscale("log")
        if ylog:
            ax.set_yscale("log")
        return m
    return ax.scatter(xpos, ypos, c=z, marker="s", s=30, **kw)


MAP_FEW = 10
MAP_NO_VALUE = "0.55"


def plot_map(run_dir, summ, args, out):
    if len(summ.axes) < 2:
        raise UserError("%s: %d swept axis; a map needs a two-parameter sweep" % (summ.path, len(summ.axes)))
    xa = args.axis or summ.axes[0]
    ya = args.axis2 or next(a for a in summ.axes if a != xa)
    for a, opt in ((xa, "--axis"), (ya, "--axis2")):
        if a not in summ.axes:
            raise UserError("%s %s: not a swept axis of %s (axes: %s)" % (opt, a, summ.path, ", ".join(summ.axes)))
    if xa == ya:
        raise UserError("--axis and --axis2 name the same axis %s" % xa)
    where = list(args.where)
    dirs = summ.directions()
    if "direction" in summ.raw and not any(k == "direction" for k, _ in where):
        where.append(("direction", "up" if (dirs == "up").any() else dirs[0]))
    mask = select_rows(summ, where)
    rest = [a for a in summ.axes if a not in (xa, ya) and len(set(np.array(summ.raw[a])[mask])) > 1]
    if rest:
        raise UserError("axes %s also vary: fix them with --where NAME=VALUE" % ", ".join(rest))
    if not summ.has("period"):
        raise UserError("%s: no column 'period' (written by `gearsweep run`)" % summ.path)
    col = map_column(summ, args)
    if col == "dynamics" and not summ.has("dynamics"):
        raise UserError("%s: no column 'dynamics' (written with lyapunov > 0)" % summ.path)
    idx = np.nonzero(mask)[0]
    xpos, xcats = axis_positions(summ.raw[xa])
    ypos, ycats = axis_positions(summ.raw[ya])
    xs, ys = np.unique(xpos[idx]), np.unique(ypos[idx])
    ix, iy = np.searchsorted(xs, xpos[idx]), np.searchsorted(ys, ypos[idx])
    cells = set(zip(ix.tolist(), iy.tolist()))
    grid = len(cells) == len(idx) == len(xs) * len(ys)
    from matplotlib.colors import ListedColormap, BoundaryNorm, TwoSlopeNorm
    from matplotlib.patches import Patch

    def classes(kind):
        """(names, colours, codes, title) of the dynamics or the period map."""
        if kind == "dynamics":
            names, colours, codes = dynamics_categories(summ, idx)
            return names, colours, codes, "dynamics"
        numeric, codes = period_categories(summ, idx)
        names = ["period %d" % p for p in numeric] + [n for n, _ in PERIOD_EXTRA]
        colours = periodic_colours(len(numeric)) + [c for _, c in PERIOD_EXTRA]
        return names, colours, codes, "detected period of the Poincaré map"

    # the panels: the motion (dynamics where summary.csv has it, else the period), then the
    # column asked for — one panel when that is the motion's own classes
    motion = "dynamics" if summ.has("dynamics") else "period"
    panels = [col] if col in ("dynamics", "period") else [motion, col]
    values = None
    if col not in ("dynamics", "period"):
        values = summ.num(col)
        values[~summ.ok] = np.nan
        if not np.any(np.isfinite(values[idx])):
            raise UserError("--coord %s: column %s holds no number for the jobs mapped (a failed sweep, or a "
                            "column of text)" % (args.coord, col))
    fixed = fixed_text(run_dir, summ.axes, where)
    fig, axs = out.figure(1, len(panels))
    for k, ax in enumerate(axs[0]):
        what = panels[k]
        if what in ("dynamics", "period"):
            names, colours, codes, title = classes(what)
            cmap = ListedColormap(colours)
            norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
            draw_cells(ax, grid, xs, ys, xcats, ycats, ix, iy, xpos[idx], ypos[idx], codes[idx].astype(float),
                       dict(cmap=cmap, norm=norm))
            present = sorted(set(codes[idx].tolist()))
            ax.legend(handles=[Patch(color=colours[j], label=names[j]) for j in present],
                      loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0, fontsize=7)
            ax.set_title(title)
        else:
            z = values[idx]
            if what.startswith("lyap_") and not what.endswith("_err"):
                # a diverging scale centred on 0: contraction blue, growth red
                lim = float(np.nanmax(np.abs(z))) or 1.0
                kw = dict(cmap="RdBu_r", norm=TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim))
            else:
                kw = dict(cmap="viridis")
            # a cell without a value (a failed job) shows the background: grey, off every scale
            ax.set_facecolor(MAP_NO_VALUE)
            m = draw_cells(ax, grid, xs, ys, xcats, ycats, ix, iy, xpos[idx], ypos[idx], z, kw)
            cb = fig.colorbar(m, ax=ax)
            cb.set_label(column_label(what))
            ax.set_title(column_label(what).split(" [")[0])
        ax.set_xlabel(label(xa))
        ax.set_ylabel(label(ya))
        set_axis_ticks(ax, xcats, "x")
        set_axis_ticks(ax, ycats, "y")
        # few values: a tick at each (the cells' edges are halfway between them)
        if xcats is None and len(xs) <= MAP_FEW:
            ax.set_xticks(xs)
        if ycats is None and len(ys) <= MAP_FEW:
            ax.set_yticks(ys)
    fig.suptitle(title_for("Two-parameter map", "%s and %s" % (NAMES.get(xa, xa), NAMES.get(ya, ya)), fixed))
    out.save(fig, "map_%s_%s%s" % (xa, ya, "" if col == "%s_%s_um" % ("y_p", "p2p") else "_" + col))


# ---------------------------------------------------------------------------------------
# Basins of attraction: attractors.csv and basins.npy of `gearsweep attractors DIR`
# ---------------------------------------------------------------------------------------

class Attractors(Columns):
    """DIR/attractors.csv (one row per sweep point and attractor, id −1: unsettled) with
    DIR/basins.npy (rows job, point, start, attractor [, direction])."""

    def __init__(self, run_dir):
        path = os.path.join(run_dir, "attractors.csv")
        need_file(path, "the attractors of a [basins] run (run `gearsweep attractors %s` first)" % run_dir)
        rows = gsresult.read_csv_table(path)
        if not rows or not rows[0] or rows[0][0] != "point" or "attractor" not in rows[0]:
            raise UserError("%s: not written by `gearsweep attractors`" % path)
        self.path = path
        self.header = rows[0]
        body = [r for r in rows[1:] if r]
        self.raw = {h: [r[j] for r in body] for j, h in enumerate(self.header)}
        self.id = np.array([int(v) for v in self.raw["attractor"]])
        self.point = np.array([int(v) for v in self.raw["point"]])
        bpath = os.path.join(run_dir, "basins.npy")
        need_file(bpath, "the attractor of every job (`gearsweep attractors %s`)" % run_dir)
        try:
            self.basins = gsresult.load_npy(bpath).astype(float)
        except (OSError, ValueError) as e:
            raise UserError("%s: not a readable .npy file: %s" % (bpath, e))
        if self.basins.ndim != 2 or self.basins.shape[1] not in (4, 5):
            raise UserError("%s: expected rows job, point, start, attractor [, direction], found shape %s"
                            % (bpath, self.basins.shape))

    def describe(self, i):
        """A legend text for row i: id, period, y_p p2p."""
        a = self.id[i]
        if a < 0:
            return "unsettled"
        per = self.raw["period"][i]
        per = "period " + per if per != "aperiodic" else "aperiodic"
        return "attractor %d: %s, y_p p2p %.3g μm" % (a, per, float(self.raw["y_p_p2p_um"][i]))


def attractor_colours(ids):
    """A fixed colour per attractor id (tab10 without its grey, then Dark2), grey for unsettled (−1)."""
    plt = pyplot()
    palette = [plt.get_cmap("tab10")(k) for k in (0, 1, 2, 3, 4, 5, 6, 8, 9)] + \
        [plt.get_cmap("Dark2")(k) for k in range(8)]
    return {a: ("0.6" if a < 0 else palette[a % len(palette)]) for a in ids}


def start_columns(summ):
    return [h for h in summ.header if h.startswith("start_")]


def plot_basins(run_dir, summ, args, out):
    att = Attractors(run_dir)
    cols = start_columns(summ)
    if len(cols) != 2:
        raise UserError("%s: a basin image needs starts on a grid of two coordinates ([basins] grid = N, M); "
                        "this run varies %d" % (summ.path, len(cols)))
    mask = select_rows(summ, args.where)
    b = att.basins
    if b.shape[0] != summ.n:
        raise UserError("%s: %d rows, summary.csv %d: not of this run" % (os.path.join(run_dir, "basins.npy"),
                                                                          b.shape[0], summ.n))
    points = sorted(set(b[mask, 1].astype(int).tolist()))
    if not points:
        raise UserError("--where leaves no job")
    from matplotlib.colors import ListedColormap, BoundaryNorm
    from matplotlib.patches import Patch
    ids = sorted(set(att.id.tolist()) | set(b[:, 3].astype(int).tolist()) - {-2})
    colours = attractor_colours(ids)
    cmap = ListedColormap([colours[a] for a in ids])
    norm = BoundaryNorm(np.arange(len(ids) + 1) - 0.5, len(ids))
    code = {a: k for k, a in enumerate(ids)}
    coord = [c[len("start_"):].rsplit("_", 1)[0] for c in cols]
    coord = [c[:-2] if c.endswith("_m") else c for c in coord]  # start_v_x_m_s → v_x
    # the starts in the units the figures show (μm as given; m/s as mm/s)
    xs_all, ys_all = (summ.num(c) * (1e3 if k.startswith("v_") else 1.0) for c, k in zip(cols, coord))
    pc = None
    if all(c in COORDS for c in coord) and os.path.isfile(os.path.join(run_dir, "poincare.npy")):
        pc, _ = load_poincare(run_dir, summ)
    fig, axs = out.figure(1, len(points))
    for ax, p in zip(axs[0], points):
        sel = mask & (b[:, 1].astype(int) == p)
        xs, ys = np.unique(xs_all[sel]), np.unique(ys_all[sel])
        if len(xs) * len(ys) != int(sel.sum()) or len(xs) < 2 or len(ys) < 2:
            raise UserError("%s: a basin image needs starts on a grid of two coordinates ([basins] grid = N, M); "
                            "these %d starts are not one" % (summ.path, int(sel.sum())))
        Z = np.full((len(ys), len(xs)), np.nan)
        ix, iy = np.searchsorted(xs, xs_all[sel]), np.searchsorted(ys, ys_all[sel])
        Z[iy, ix] = [code.get(int(a), np.nan) for a in b[sel, 3]]
        xe, _ = cell_edges(xs)
        ye, _ = cell_edges(ys)
        ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z), shading="flat", cmap=cmap, norm=norm)
        rows = [i for i in range(len(att.id)) if att.point[i] == p]
        handles = []
        for i in rows:
            a = att.id[i]
            frac = float(att.raw["fraction"][i])
            handles.append(Patch(color=colours[a], label="%s (%.0f %%)" % (att.describe(i), 100 * frac)))
            if pc is not None and a >= 0:
                rep = int(att.raw["representative"][i])
                pts = pc[pc[:, 0] == rep]
                px = pts[:, 3 + COORDS.index(coord[0])] * coord_scale(coord[0])[0]
                py = pts[:, 3 + COORDS.index(coord[1])] * coord_scale(coord[1])[0]
                # white discs ringed in the attractor's colour on a black halo: they stand out
                # on every basin, their own included
                ax.plot(px, py, "o", ms=6.5, mfc="none", mec="k", mew=2.2, zorder=3)
                ax.plot(px, py, "o", ms=5, mfc="white", mec=colours[a], mew=1.5, zorder=4)
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xlabel("start %s" % coord_label(coord[0]))
        ax.set_ylabel("start %s" % coord_label(coord[1]))
        where = ", ".join(value_text(a, summ.raw[a][int(np.nonzero(sel)[0][0])]) for a in summ.axes)
        ax.set_title(where or "basins")
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0, fontsize=7)
    fig.suptitle("Basins of attraction: the attractor each start ends on (circles: its Poincaré points)")
    out.save(fig, "basins_%s_%s" % tuple(coord))


def plot_fractions(run_dir, summ, args, out):
    att = Attractors(run_dir)
    axis = args.axis or (summ.axes[0] if summ.axes else None)
    if axis is None or axis not in att.raw:
        raise UserError("%s: basin fractions need a swept axis (%s)" % (att.path, axis or "none"))
    x_of_point = {}
    for p, v in zip(att.point, att.raw[axis]):
        x_of_point[int(p)] = float(v)
    points = sorted(x_of_point, key=lambda p: x_of_point[p])
    x = np.array([x_of_point[p] for p in points])
    ids = sorted(set(att.id.tolist()), key=lambda a: (a < 0, a))
    F = np.zeros((len(ids), len(points)))
    for i in range(len(att.id)):
        F[ids.index(att.id[i]), points.index(int(att.point[i]))] = float(att.raw["fraction"][i])
    colours = attractor_colours(ids)
    # each id with the range of y_p p2p it spans along the axis
    p2p = {}
    for i in range(len(att.id)):
        if att.id[i] >= 0:
            p2p.setdefault(att.id[i], []).append(float(att.raw["y_p_p2p_um"][i]))
    desc = {a: "unsettled" if a < 0 else "attractor %d: y_p p2p %s μm" % (
        a, "%.3g" % min(p2p[a]) if min(p2p[a]) == max(p2p[a]) else "%.3g–%.3g" % (min(p2p[a]), max(p2p[a])))
        for a in ids}
    fig, axs = out.figure()
    ax = axs[0][0]
    ax.stackplot(x, F, colors=[colours[a] for a in ids], labels=[desc[a] for a in ids], step=None)
    for v in x:  # where the fractions were computed
        ax.axvline(v, color="w", lw=0.5, alpha=0.6)
    n = [int(v) for v in att.raw["jobs"]]
    N = max(round(n[i] / float(att.raw["fraction"][i])) for i in range(len(n)) if float(att.raw["fraction"][i]) > 0)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(0, 1)
    ax.set_xlabel(label(axis))
    ax.set_ylabel("fraction of starting states")
    ax.set_title("Basin fractions (stacked; %d starts per point, standard error ≤ %.2f)" % (N, 0.5 / math.sqrt(N)))
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0, fontsize=7)
    out.save(fig, "fractions_%s" % axis)


# ---------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------

def parse_size(s):
    try:
        w, h = (float(v) for v in s.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError("'%s': expected WIDTHxHEIGHT in inches, e.g. 8x5" % s)
    if not (0 < w <= 100 and 0 < h <= 100):
        raise argparse.ArgumentTypeError("'%s': width and height must be in (0, 100] inches" % s)
    return (w, h)


def parse_range(s):
    try:
        a, b = (float(v) for v in s.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError("'%s': expected T0:T1 in seconds, e.g. 2.95:2.96" % s)
    if not a < b:
        raise argparse.ArgumentTypeError("'%s': T0 must be below T1" % s)
    return (a, b)


def parse_where(s):
    if "=" not in s:
        raise argparse.ArgumentTypeError("'%s': expected NAME=VALUE" % s)
    k, v = s.split("=", 1)
    return (k.strip(), v.strip())


def positive(s):
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError("'%s' is not a number" % s)
    if not v > 0:
        raise argparse.ArgumentTypeError("'%s' must be > 0" % s)
    return v


def comma_list(s):
    items = [x.strip() for x in s.split(",") if x.strip()]
    if not items:
        raise argparse.ArgumentTypeError("empty list")
    return items


KINDS = {
    "bifurcation": plot_bifurcation, "amplitude": plot_amplitude, "time": plot_time,
    "spectrum": plot_spectrum, "phase": plot_phase, "map": plot_map,
    "basins": plot_basins, "fractions": plot_fractions,
}


def build_parser():
    p = argparse.ArgumentParser(
        prog=PROG, description="Figures of a gearsweep result directory (`gearsweep sim -o DIR`, `gearsweep hbm -o DIR` or "
        "`gearsweep run SPEC -o DIR`). Each kind writes DIR/<kind>_<what>.<format> unless -o/--out-dir say "
        "otherwise, and prints the paths it wrote.",
        epilog="Exit status: 0 ok, 2 bad input, 3 numpy/matplotlib missing (scripts/install_deps.sh plot).")
    sub = p.add_subparsers(dest="kind", metavar="KIND")
    sub.required = True

    def common(sp, single=True):
        sp.add_argument("dir", metavar="DIR", help="result directory")
        if single:
            sp.add_argument("-o", "--output", metavar="FILE", help="write the figure here")
        sp.add_argument("--out-dir", metavar="D", help="directory for the figures (default: DIR)")
        sp.add_argument("--format", choices=FORMATS, help="png (default, or the -o file's extension), svg or pdf")
        sp.add_argument("--dpi", type=positive, default=100.0, help="dots per inch (default 100)")
        sp.add_argument("--size", type=parse_size, default=(8.0, 5.0), metavar="WxH",
                        help="figure size in inches (default 8x5); pixels = size × dpi")
        sp.add_argument("--where", type=parse_where, action="append", default=[], metavar="NAME=VALUE",
                        help="keep only jobs with this axis value (or direction=up|down); repeatable")

    def job_opts(sp):
        sp.add_argument("--job", type=int, help="job id in a run directory (needs DIR/timeseries_N[_up|_down].npy)")
        sp.add_argument("--direction", choices=["up", "down"],
                        help="continuation branch of the job (default: up when both were kept)")
        sp.add_argument("--f-mesh", type=positive, metavar="HZ",
                        help="mesh frequency (default: from spectrum.csv, or z_p n / 60 from the job's "
                        "axes, the manifest or the defaults of the model, §7)")

    s = sub.add_parser("bifurcation", help="swept parameter vs Poincaré samples (up/down branches)")
    common(s)
    s.add_argument("--coord", default="y_p", help="state coordinate (default y_p; %s)" % " ".join(COORDS))
    s.add_argument("--axis", help="swept axis on x (default: the first)")
    s.add_argument("--dot-size", type=positive, default=4.0, help="marker area in points² (default 4)")
    s.add_argument("--lyapunov", action="store_true",
                   help="λ₁ ± its uncertainty in a panel under the diagram, backgrounds shaded by dynamics "
                   "(a run with lyapunov ≥ 1)")
    s.add_argument("--branches", metavar="SHOOTDIR",
                   help="draw the branches of `gearsweep shoot -o SHOOTDIR` over the dots: stable solid, "
                   "unstable dashed, bifurcations marked and labelled")

    s = sub.add_parser("amplitude", help="a statistic of observables vs the swept parameter")
    common(s)
    s.add_argument("--obs", type=comma_list, default=["y_p", "z_p"],
                   help="comma-separated observables (%s) or summary columns; default y_p,z_p" % " ".join(OBS))
    s.add_argument("--stat", choices=STATS, default="p2p", help="default p2p")
    s.add_argument("--axis", help="swept axis on x (default: the first)")

    for name, hlp in (("time", "time history of one job"), ("spectrum", "amplitude spectrum of one job")):
        s = sub.add_parser(name, help=hlp)
        common(s)
        job_opts(s)
        s.add_argument("--obs", dest="obs_ts", type=comma_list, default=["y_p", "z_p"],
                       help="comma-separated time-series columns (default y_p,z_p)")
        if name == "spectrum":
            s.add_argument("--max-order", type=positive, default=5.0,
                           help="highest mesh order shown (default 5)")
        else:
            s.add_argument("--t-range", type=parse_range, metavar="T0:T1",
                           help="part of the window to show, in s (default: its last %d mesh periods)" % TIME_SPAN)
            s.add_argument("--whole", action="store_true",
                           help="draw the whole window (default: the last %d mesh periods of a longer one)"
                           % TIME_SPAN)

    s = sub.add_parser("phase", help="phase portrait of one job with its Poincaré points")
    common(s)
    job_opts(s)
    s.add_argument("--coord", default="y_p", help="displacement (default y_p)")
    s.add_argument("--t-range", type=parse_range, metavar="T0:T1",
                   help="part of the window to show, in s (default: all of it)")
    s.add_argument("--strobe", choices=["job", "mesh", "shaft"], default="job",
                   help="sim directories: sample every stroboscopic period of the job (default: its `poincare`, "
                   "auto = the shaft period when torque_fluct ≠ 0, else the mesh period), or every mesh or shaft "
                   "period; run directories use poincare.npy")

    s = sub.add_parser("map", help="two-parameter sweep: map of the dynamics (or the detected period) and of a "
                       "result")
    common(s)
    s.add_argument("--axis", help="axis on x (default: the first)")
    s.add_argument("--axis2", help="axis on y (default: the next)")
    s.add_argument("--coord", default="y_p",
                   help="the right-hand map: an observable (%s, with --stat; default y_p) or a column of summary.csv "
                        "(lyap_1, force_ratio, …); dynamics or period: that map alone" % " ".join(OBS))
    s.add_argument("--stat", choices=STATS, default="p2p", help="default p2p")

    s = sub.add_parser("frf", help="harmonic balance (`gearsweep hbm -o DIR`): response curve with "
                       "stability and bifurcations")
    common(s)
    s.add_argument("--obs", type=comma_list, default=["y_p", "z_p"],
                   help="comma-separated observables (%s) or frf.csv columns (e.g. delta_y_h2_um); "
                   "default y_p,z_p" % " ".join(OBS))
    s.add_argument("--stat", choices=["p2p", "mean"], default="p2p", help="default p2p")

    s = sub.add_parser("curves", help="`gearsweep shoot` with curve_param: the bifurcation curves in two "
                       "parameters, over a sweep's map of dynamics")
    common(s)
    s.add_argument("--map", metavar="RUNDIR", help="a grid sweep of the same two axes with lyapunov ≥ 1: its "
                   "`dynamics` drawn under the curves")

    s = sub.add_parser("basins", help="[basins] grid after `gearsweep attractors`: the starting plane "
                       "coloured by attractor")
    common(s)

    s = sub.add_parser("fractions", help="[basins] run after `gearsweep attractors`: basin fractions vs "
                       "the swept parameter, stacked")
    common(s)
    s.add_argument("--axis", help="swept axis on x (default: the first)")

    s = sub.add_parser("all", help="every kind of figure DIR supports")
    common(s, single=False)
    s.add_argument("--job", type=int, help="job for time/spectrum/phase (default: every kept time series)")
    s.add_argument("--whole", action="store_true", help="time histories over the whole window")
    return p


def namespace(base, **kw):
    ns = argparse.Namespace(**vars(base))
    for k, v in kw.items():
        setattr(ns, k, v)
    return ns


def run_all(run_dir, summ, args, out):
    """Every figure the directory's files allow; a kind that cannot be drawn is named on
    stderr, and it is an error only if nothing could be drawn."""
    dflt = dict(output=None, coord="y_p", axis=None, axis2=None, dot_size=4.0, obs=["y_p", "z_p"],
                stat="p2p", obs_ts=["y_p", "z_p"], f_mesh=None, max_order=5.0, strobe="mesh", whole=getattr(args, "whole", False))
    plans = []
    if summ.axes:
        if os.path.isfile(os.path.join(run_dir, "poincare.npy")):
            plans += [("bifurcation", dict(coord="y_p")), ("bifurcation", dict(coord="z_p"))]
        plans.append(("amplitude", {}))
        if len(summ.axes) >= 2 and summ.has("period"):
            plans.append(("map", {}))
    if os.path.isfile(os.path.join(run_dir, "timeseries.npy")) and args.job is None:
        series = [(None, None)]
    else:
        # the kept series that --where (axis values, direction) leaves in
        keep = select_rows(summ, args.where)
        series = [(j, d) for j, d in kept_series(run_dir) if (args.job is None or j == args.job)
                  and summ.find_row(j, d) >= 0 and keep[summ.find_row(j, d)]]
        if args.job is not None and not series:
            series = [(args.job, None)]  # so that the missing file is reported
    for j, d in series:
        kw = dict(job=j, direction=d)
        plans += [("time", kw), ("spectrum", kw), ("phase", kw)]
    if not plans:
        raise UserError("%s: nothing to draw (no axes, no poincare.npy, no time series)" % run_dir)
    failures = []
    for kind, kw in plans:
        d = dict(dflt)
        d.update(kw)
        try:
            KINDS[kind](run_dir, summ, namespace(args, **d), out)
        except UserError as e:
            failures.append("%s: %s" % (kind, e))
    for f in failures:
        print("%s: skipped %s" % (PROG, f), file=sys.stderr)
    if len(failures) == len(plans):
        raise UserError("%s: no figure could be drawn" % run_dir)


def main(argv=None):
    args = build_parser().parse_args(argv)
    if np is None:
        print("%s: numpy is not installed for %s (scripts/install_deps.sh plot)" % (PROG, sys.executable),
              file=sys.stderr)
        return 3
    import importlib.util
    # Only looked up here (importing it costs most of a second; figures import it when drawn).
    if importlib.util.find_spec("matplotlib") is None:
        print("%s: matplotlib is not installed for %s (scripts/install_deps.sh plot)" % (PROG, sys.executable),
              file=sys.stderr)
        return 3
    try:
        run_dir = args.dir
        if not os.path.isdir(run_dir):
            raise UserError("%s: no such directory" % run_dir)
        out = Out(args, run_dir)
        if args.kind == "curves":
            plot_curves(run_dir, args, out)
            for path in out.written:
                print(path)
            return 0
        if is_hbm_dir(run_dir) or args.kind == "frf":
            if args.kind not in ("frf", "all"):
                raise UserError("%s: a `gearsweep hbm` directory (frf.csv, no summary.csv): draw it with "
                                "`plot.py frf` or `plot.py all`" % run_dir)
            plot_frf(run_dir, namespace(args, obs=getattr(args, "obs", ["y_p", "z_p"]),
                                        stat=getattr(args, "stat", "p2p")), out)
            for path in out.written:
                print(path)
            return 0
        summ = Summary(os.path.join(run_dir, "summary.csv"))
        if args.kind == "all":
            run_all(run_dir, summ, args, out)
        else:
            KINDS[args.kind](run_dir, summ, args, out)
    except UserError as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 2
    for path in out.written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
