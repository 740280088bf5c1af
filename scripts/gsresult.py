"""Reading a gearsweep result directory: the one reader that the scripts share.

A directory of `gearsweep run` holds summary.csv, poincare.npy, timing.csv, manifest.json
and timeseries_<job>[_up|_down].npy; one of `gearsweep sim` holds summary.csv,
timeseries.npy, spectrum.csv and manifest.json; one of `gearsweep hbm` frf.csv, coeffs.npy,
manifest.json and, for a single point, orbit.npy (sweeps/README.md says what each holds).
The column names below are the ones the program writes (src/observe.c holds the C list,
MODEL.md §2 the state order): a run's manifest.json names the Poincaré columns itself, and
readers prefer its names.  The parameters' symbols, units and defaults are the program's
own key table (`gearsweep params --json`, kept beside this file as params.json by
`make readme`).

Standard library only at import; numpy is imported by the functions that return arrays.
"""
import csv
import functools
import json
import os

# the five coordinates and their velocities in state order, then the derived δ_y (MODEL.md §2, §8)
STATES = ["y_p", "z_p", "y_g", "z_g", "x", "v_y_p", "v_z_p", "v_y_g", "v_z_g", "v_x"]
COORDS = STATES + ["delta_y"]
# a time-history row (timeseries*.npy) and a Poincaré row (poincare.npy, before direction)
TS_COLS = ["t"] + COORDS + ["F_y"]
PC_COLS = ["job", "k", "t"] + COORDS
# the displacement channels and the statistics of summary.csv (<obs>_<stat>_um)
OBS = ["y_p", "z_p", "y_g", "z_g", "x", "delta_y"]
STATS = ["mean", "min", "max", "p2p", "rms"]

# `gearsweep params --json` at the defaults: every key's section, symbol, unit and default
PARAMS_JSON = os.path.join(os.path.dirname(os.path.abspath(__file__)), "params.json")


@functools.lru_cache(maxsize=None)
def param_keys():
    """Every key of [model], [run] and [hbm] (the names are unique across the sections):
    {key: {"section", "symbol" ("" if none), "unit" ("" if dimensionless), "value" (the
    default, in the user unit)}}, from params.json (OSError, ValueError when unreadable)."""
    with open(PARAMS_JSON, encoding="utf-8") as f:
        table = json.load(f)
    keys = {}
    for section, entries in table["parameters"].items():
        for key, entry in entries.items():
            keys[key] = dict(entry, section=section)
    return keys


def param_default(key):
    """The default of a key, in its user unit (KeyError for an unknown key)."""
    return param_keys()[key]["value"]


def read_csv(path):
    """A CSV file with a header line as a list of dicts (OSError when unreadable)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_csv_table(path):
    """A CSV file as a list of lists of fields, header included (OSError, csv.Error,
    UnicodeDecodeError when unreadable)."""
    with open(path, newline="") as f:
        return list(csv.reader(f))


def summary_path(run_dir):
    return os.path.join(run_dir, "summary.csv")


def read_summary(run_dir):
    """DIR/summary.csv as a list of dicts, one per row."""
    return read_csv(summary_path(run_dir))


def read_timing(run_dir):
    """DIR/timing.csv as a list of dicts (job, [direction,] thread, wall_s)."""
    return read_csv(os.path.join(run_dir, "timing.csv"))


def read_manifest(run_dir):
    """DIR/manifest.json as a dict, or None when it is missing or not a JSON object."""
    try:
        with open(os.path.join(run_dir, "manifest.json")) as f:
            m = json.load(f)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return m if isinstance(m, dict) else None


def poincare_names(run_dir, ncols):
    """The names of poincare.npy's ncols columns: the manifest's when it names that many,
    else PC_COLS (with direction as a 15th column: continuation = both); None otherwise."""
    m = read_manifest(run_dir)
    names = m.get("poincare_columns") if m else None
    if isinstance(names, list) and len(names) == ncols:
        return [str(n) for n in names]
    if ncols == len(PC_COLS):
        return list(PC_COLS)
    if ncols == len(PC_COLS) + 1:
        return PC_COLS + ["direction"]
    return None


def load_npy(path):
    """A .npy file as an array, without pickles (OSError, ValueError when unreadable)."""
    import numpy as np
    return np.load(path, allow_pickle=False)


def load_poincare(run_dir):
    """DIR/poincare.npy as an array (rows: job, k, t, states, delta_y[, direction])."""
    return load_npy(os.path.join(run_dir, "poincare.npy"))


def read_frf(run_dir):
    """DIR/frf.csv of `hbm` as a list of dicts, one per point of the curve."""
    return read_csv(os.path.join(run_dir, "frf.csv"))


def load_orbit(run_dir):
    """DIR/orbit.npy of a single-point `hbm`: one base period, rows t, q, q', q'' (5 each), δ_y."""
    return load_npy(os.path.join(run_dir, "orbit.npy"))


def is_shoot_dir(run_dir):
    """A `gearsweep shoot -o DIR` directory (branch.csv, no summary.csv)."""
    return os.path.isfile(os.path.join(run_dir, "branch.csv")) and not os.path.isfile(summary_path(run_dir))


def read_shoot(run_dir):
    """The files of `gearsweep shoot -o DIR`: {"branch": rows of branch.csv, "branches":
    rows of branches.csv, "bifurcations": rows of bifurcations.csv, "poincare": the array of
    poincare.npy ([slice, value,] branch, point, k, parameter, the 10 states at k T_c, SI),
    "param": the continuation parameter's column name, "slices": whether rows lead with a
    slice and its curve_param value; "curves": rows of bifurcation_curves.csv or None}
    (OSError, ValueError when a file is unreadable)."""
    d = {"branch": read_csv(os.path.join(run_dir, "branch.csv")),
         "branches": read_csv(os.path.join(run_dir, "branches.csv")),
         "bifurcations": read_csv(os.path.join(run_dir, "bifurcations.csv")),
         "poincare": load_npy(os.path.join(run_dir, "poincare.npy"))}
    head = read_csv_table(os.path.join(run_dir, "branch.csv"))[0]
    d["slices"] = head[0] == "slice"
    d["curve_param"] = head[1] if d["slices"] else None
    d["param"] = head[5] if d["slices"] else head[3]
    path = os.path.join(run_dir, "bifurcation_curves.csv")
    d["curves"] = read_csv(path) if os.path.isfile(path) else None
    return d


def timeseries_path(run_dir, job=None, direction=None):
    """DIR/timeseries.npy of a sim (job None), else DIR/timeseries_<job>[_<direction>].npy."""
    if job is None:
        return os.path.join(run_dir, "timeseries.npy")
    return os.path.join(run_dir, "timeseries_%d%s.npy" % (int(job), "_" + direction if direction else ""))


# --- a sweep along one axis, by continuation branch ----------------------------------------

def read_branches(path, axis="speed_rpm"):
    """A summary.csv of a sweep along `axis` as {"up": {value: row}, "down": {value: row}}, the
    successful rows only (a run without continuation = both files its rows under "up")."""
    out = {"up": {}, "down": {}}
    for r in read_csv(path):
        if r["status"] == "ok":
            out[r.get("direction") or "up"][float(r[axis])] = r
    return out


def period_class(row):
    """The detected period of a summary row in words: "period N", "aperiodic" or "undetermined"."""
    p = row["period"]
    return "aperiodic" if p == "aperiodic" else ("undetermined" if p == "" else f"period {p}")


def dynamics_class(row):
    """The row's dynamics verdict (README "Dynamics"); "undetermined" where there is none."""
    return row.get("dynamics") or "undetermined"


def ranges(branch, classify=period_class):
    """[[class, first value, last value, count]] over the ascending values of a branch
    ({value: row}), consecutive values of one class, by classify(row)."""
    out = []
    for n in sorted(branch):
        c = classify(branch[n])
        if out and out[-1][0] == c:
            out[-1][2] = n
            out[-1][3] += 1
        else:
            out.append([c, n, n, 1])
    return out
