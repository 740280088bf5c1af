#!/usr/bin/python3
# tier: fast
"""The computed criteria of scripts/paper_report.py on synthetic data whose answer is known.

Each claim of MODEL.md §10 is decided by one function; here each is fed a case that must
hold, one that must not, and the edge cases (undetermined periods, no peaks, unsorted
speeds), with the expected numbers computed from the synthetic inputs, not typed in.
"""

import configparser
import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import paper_report as pr  # noqa: E402


def mesh_signal(parts, periods=37.5, per_period=64, f_mesh=750.0, seed=None, noise=0.0):
    """sum of a·sin(2π·order·f_mesh·t + φ) sampled per_period times a mesh period, like a
    kept time series over the paper's 50 ms window at 1000 r/min (37.5 mesh periods)."""
    n = int(round(periods * per_period))
    dt = 1.0 / (f_mesh * per_period)
    t = np.arange(n) * dt
    y = 3.0 + np.zeros(n)                                   # a mean, which must not count
    for i, (order, a) in enumerate(parts):
        y += a * np.sin(2 * np.pi * order * f_mesh * t + 0.3 * i)
    if noise:
        y += noise * np.random.default_rng(seed).standard_normal(n)
    return y, dt, f_mesh


class AmplitudeTable(unittest.TestCase):
    def test_ratios_of_both_readings(self):
        r = pr.amplitude_row("Fig. X", "speed_rpm", 900, 5.0, 0.8, 12.5, 0.04)
        self.assertAlmostEqual(r["ratio_radial_p2p"], 12.5 / 5.0)
        self.assertAlmostEqual(r["ours_radial_half_um"], 12.5 / 2)
        self.assertAlmostEqual(r["ratio_radial_half"], 12.5 / 2 / 5.0)
        self.assertAlmostEqual(r["ratio_axial_p2p"], 0.04 / 0.8)
        self.assertAlmostEqual(r["ratio_axial_half"], 0.02 / 0.8)

    def test_ratio_of_nothing_is_nan(self):
        self.assertTrue(math.isnan(pr.ratio(1.0, 0.0)))
        self.assertTrue(math.isnan(pr.ratio("", 2.0)))


class AxialTable(unittest.TestCase):
    def test_ratios_of_both_forms(self):
        r = pr.axial_row("Fig. X", "speed_rpm", 900, 0.8, 0.05, 0.4, 8.0, 8.2)
        self.assertAlmostEqual(r["ratio_static"], 0.05 / 0.8)
        self.assertAlmostEqual(r["ratio_dynamic"], 0.4 / 0.8)
        self.assertAlmostEqual(r["dynamic_over_static"], 0.4 / 0.05)
        self.assertAlmostEqual(r["radial_dynamic_over_static"], 8.2 / 8.0)

    def test_dynamic_spec_text(self):
        # the key joins the spec's own [model] section, or a [model] section of its own, so
        # that every section appears once (the spec reader refuses a repeated one)
        for text, model in (("; a spec\n[model]\ntorque_fluct = 0\n\n[sweep]\nspeed_rpm = 900, 1000\n",
                             {"torque_fluct": "0", "axial_force": "dynamic"}),
                            ("; a spec\n[sweep]\nspeed_rpm = 900, 1000\n", {"axial_force": "dynamic"})):
            out = pr.dynamic_spec_text(text)
            ini = configparser.ConfigParser(strict=True, comment_prefixes=(";",))
            ini.read_string(out)
            self.assertEqual(dict(ini["model"]), model)
            self.assertEqual(dict(ini["sweep"]), {"speed_rpm": "900, 1000"})
            self.assertEqual(ini.sections().count("model"), 1)
        with self.assertRaises(pr.ReportError):
            pr.dynamic_spec_text(text + "axial_force = static\n")


class AxialReproduction(unittest.TestCase):
    def test_within_the_factor_either_way(self):
        f = pr.AXIAL_MATCH_FACTOR
        for r, want in ((1.0, True), (f, True), (1.0 / f, True), (f * 1.01, False), (1.0 / f / 1.01, False),
                        (math.nan, False)):
            self.assertEqual(pr.axial_reproduced(r), want, r)

    def test_bearing_clearance_of_a_case(self):
        # against the specs the cases run: a [model] bearing_clearance_um of 0 removes it, a
        # study that does not set it keeps the default (20 μm), Fig. 2 sweeps it
        root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
        for study, spec, axis, cases, changes in pr.PUBLISHED:
            ini = configparser.ConfigParser(strict=True, comment_prefixes=(";",))
            ini.read(os.path.join(root, "sweeps", "paper", spec + ".ini"))
            set_bb = ini["model"].get("bearing_clearance_um") if ini.has_section("model") else None
            for value, _, _ in cases:
                row = {"axis": axis, "value": value, "changes": changes}
                want = value > 0 if axis == "bearing_clearance_um" else (set_bb is None or float(set_bb) > 0)
                self.assertEqual(pr.has_bearing_clearance(row), want, (study, value))

    def test_clearance_gain(self):
        rows = [{"axis": "bearing_clearance_um", "value": 20, "k": 6.0},
                {"axis": "torque_fluct", "value": 0, "k": 9.0},
                {"axis": "torque_fluct", "value": 0.05, "k": 1.5}]
        self.assertAlmostEqual(pr.clearance_gain(rows, "k"), 6.0 / 1.5)


class LineEnergies(unittest.TestCase):
    def test_pure_mesh_tone(self):
        e = pr.line_energies(*mesh_signal([(1.0, 2.0)]))
        self.assertGreater(e["fundamental"], 0.999)
        self.assertLess(e["harmonic_content"], 1e-3)
        self.assertLess(e["off"], 1e-3)

    def test_second_harmonic_share(self):
        a1, a2 = 2.0, 0.8
        e = pr.line_energies(*mesh_signal([(1.0, a1), (2.0, a2)]))
        self.assertAlmostEqual(e["super"], a2 ** 2 / (a1 ** 2 + a2 ** 2), delta=0.01)
        self.assertAlmostEqual(e["super_ratio"], (a2 / a1) ** 2, delta=0.01)
        self.assertLess(e["off"], 1e-3)

    def test_subharmonic_is_off_line(self):
        a1, ah = 1.0, 0.5
        e = pr.line_energies(*mesh_signal([(1.0, a1), (0.5, ah)]))
        self.assertAlmostEqual(e["off"], ah ** 2 / (a1 ** 2 + ah ** 2), delta=0.01)
        self.assertLess(e["super"], 1e-3)

    def test_shaft_sidebands_belong_to_the_line(self):
        # τ ≠ 0 modulates the mesh tone at the shaft rate (order 1/45): a long window,
        # sidebands ±1/45 order inside the ±0.1 line
        e = pr.line_energies(*mesh_signal([(1.0, 1.0), (1 + 1 / 45, 0.3), (1 - 1 / 45, 0.3)], periods=45 * 8))
        self.assertGreater(e["fundamental"], 0.999)

    def test_white_noise_is_mostly_off_line(self):
        y, dt, fm = mesh_signal([], periods=200, seed=1, noise=1.0)
        e = pr.line_energies(y, dt, fm)
        # lines of half-width 0.1 cover 20 % of each order (10 % of the first, for k = 0)
        self.assertAlmostEqual(e["off"], 1 - 2 * pr.LINE_HALF_WIDTH, delta=0.05)

    def test_too_short(self):
        with self.assertRaises(pr.ReportError):
            pr.line_energies(np.zeros(4), 1e-5, 750.0)


class Periodicity(unittest.TestCase):
    def test_period_rank(self):
        self.assertEqual(pr.period_rank("1"), 1)
        self.assertEqual(pr.period_rank("aperiodic"), math.inf)
        self.assertIsNone(pr.period_rank(""))
        for bad in ("0", "two"):
            with self.assertRaises(pr.ReportError):
                pr.period_rank(bad)

    def test_more_periodic(self):
        self.assertTrue(pr.more_periodic("1", "aperiodic"))
        self.assertTrue(pr.more_periodic("1", "3"))
        self.assertFalse(pr.more_periodic("2", "1"))
        self.assertFalse(pr.more_periodic("aperiodic", "aperiodic"))
        self.assertIsNone(pr.more_periodic("", "1"))

    def pair(self, pw="1", pc="aperiodic", ow=0.0, oc=0.05, sw=0.02, sc=0.05):
        return {"period_without": pw, "period_with": pc, "off_without": ow, "off_with": oc,
                "sup_without": sw, "sup_with": sc}

    def test_holds(self):
        c = pr.criterion_periodic([self.pair(), self.pair(pw="", pc="")])
        self.assertTrue(c["more_periodic"] and c["weaker_harmonics"] and c["holds"])

    def test_stronger_harmonics_without_clearance(self):
        # what the engine finds at the base case: periodic but with stronger mesh harmonics
        c = pr.criterion_periodic([self.pair(sw=0.075, sc=0.024)])
        self.assertTrue(c["more_periodic"])
        self.assertFalse(c["weaker_harmonics"])
        self.assertFalse(c["holds"])

    def test_less_periodic(self):
        self.assertFalse(pr.criterion_periodic([self.pair(pw="aperiodic", pc="1")])["more_periodic"])
        self.assertFalse(pr.criterion_periodic([self.pair(ow=0.1, oc=0.05)])["more_periodic"])

    def test_no_determined_period_decides_nothing(self):
        self.assertFalse(pr.criterion_periodic([self.pair(pw="", pc="")])["more_periodic"])


class Shift(unittest.TestCase):
    def test_quasi_static(self):
        # resting on one side of the clearance: the mean moves by b_b exactly
        static = -1.39
        c = pr.criterion_shift(static - 20.0, static, 20.0)
        self.assertAlmostEqual(c["ratio"], 1.0)
        self.assertTrue(c["holds"])

    def test_half(self):
        c = pr.criterion_shift(-12.4, -1.4, 20.0)
        self.assertAlmostEqual(c["shift"], 11.0)
        self.assertFalse(c["holds"])

    def test_tolerance_edges(self):
        self.assertTrue(pr.criterion_shift(20 * (1 + pr.SHIFT_TOL) * 0.999, 0.0, 20.0)["holds"])
        self.assertFalse(pr.criterion_shift(20 * (1 + pr.SHIFT_TOL) * 1.001, 0.0, 20.0)["holds"])


class Fluct(unittest.TestCase):
    def test_axial_more(self):
        c = pr.criterion_fluct(8.0, 8.4, 1.0, 1.5)
        self.assertAlmostEqual(c["radial_increase"], 0.05)
        self.assertAlmostEqual(c["axial_increase"], 0.5)
        self.assertTrue(c["holds"])

    def test_radial_more(self):
        self.assertFalse(pr.criterion_fluct(8.0, 12.0, 1.0, 1.1)["holds"])
        self.assertFalse(pr.criterion_fluct(8.0, 7.0, 1.0, 0.95)["holds"])   # both fall


class Speed(unittest.TestCase):
    speeds = list(range(400, 4001, 200))

    def test_saturating_curve_holds(self):
        a = [1 - math.exp(-n / 1000.0) for n in self.speeds]
        c = pr.criterion_speed(self.speeds, a)
        self.assertAlmostEqual(c["rise_ratio"], (1 - math.exp(-1.2)) / (1 - math.exp(-0.4)))
        p = [1 - math.exp(-n / 1000.0) for n in range(3000, 4001, 200)]
        self.assertAlmostEqual(c["plateau_spread"], (max(p) - min(p)) / (sum(p) / len(p)))
        self.assertTrue(c["rises"] and c["levels_off"] and c["holds"])

    def test_linear_curve_does_not_level_off(self):
        c = pr.criterion_speed(self.speeds, [float(n) for n in self.speeds])
        self.assertTrue(c["rises"])
        self.assertFalse(c["levels_off"])
        self.assertFalse(c["holds"])

    def test_dip_in_the_rise(self):
        a = [1 - math.exp(-n / 1000.0) for n in self.speeds]
        a[self.speeds.index(800)] *= 1.5                   # 800 → 1000 then falls by a third
        c = pr.criterion_speed(self.speeds, a)
        self.assertGreater(c["worst_drop"], pr.RISE_DROP_TOL)
        self.assertFalse(c["rises"])

    def test_order_of_rows_does_not_matter(self):
        a = [1 - math.exp(-n / 1000.0) for n in self.speeds]
        ref = pr.criterion_speed(self.speeds, a)
        c = pr.criterion_speed(self.speeds[::-1], a[::-1])
        self.assertEqual(ref, c)

    def test_too_few_speeds(self):
        with self.assertRaises(pr.ReportError):
            pr.criterion_speed([400, 3000, 4000], [1, 2, 2])


def bumpy(x, h_small, h_big=2.0, at=900.0):
    """a floor of 1, a super-harmonic peak of height h_small at `at` (width 30 r/min) and
    the primary resonance of height h_big at 1500 r/min (width 100)."""
    return [1.0 + h_small * math.exp(-((v - at) / 30.0) ** 2) + h_big * math.exp(-((v - 1500.0) / 100.0) ** 2)
            for v in x]


class Peaks(unittest.TestCase):
    x = [float(v) for v in range(400, 2601, 20)]

    def test_one_peak(self):
        pk = pr.peaks_in_band(self.x, bumpy(self.x, 0.5), 400, 1445)
        self.assertEqual(len(pk), 1)
        x0, y0, prom = pk[0]
        self.assertEqual(x0, 900.0)
        # valleys: the floor (1 + the big peak's tail there) on both sides
        floor = min(bumpy([v for v in self.x if 400 <= v <= 900], 0.5))
        self.assertAlmostEqual(prom, y0 - max(floor, min(bumpy([v for v in self.x if 900 <= v <= 1445], 0.5))))
        self.assertAlmostEqual(prom, 0.5, delta=1e-3)

    def test_prominence_uses_the_higher_valley(self):
        # peak 5 at x = 2: valleys 0 (left, to the band end) and 2 (right, before the 10);
        # peak 4 at x = 4: valleys 3 (left, before the 5) and 2 (right, before the 10)
        x = [0, 1, 2, 3, 4, 5, 6]
        y = [0, 1, 5, 3, 4, 2, 10]
        self.assertEqual(pr.peaks_in_band(x, y, 0, 6), [(2, 5, 5 - 2), (4, 4, 4 - 3)])
        # the band cuts the walk: from x = 1 the left valley is 1
        self.assertEqual(pr.peaks_in_band(x, y, 1, 6)[0], (2, 5, 5 - 2))
        self.assertEqual(pr.peaks_in_band(x, [0, 1, 5, 3, 4, 4.5, 0], 0, 6)[0], (2, 5, 5 - 0))

    def test_peak_outside_band_is_ignored(self):
        self.assertEqual(pr.peaks_in_band(self.x, bumpy(self.x, 0.0), 400, 1445), [])

    def test_most_prominent_first(self):
        y = [a + b - 1.0 for a, b in zip(bumpy(self.x, 0.2, 0.0, 600.0), bumpy(self.x, 0.6, 0.0, 1100.0))]
        pk = pr.peaks_in_band(self.x, y, 400, 1445)
        self.assertEqual([p[0] for p in pk], [1100.0, 600.0])


class Damping(unittest.TestCase):
    x = [float(v) for v in range(400, 2601, 20)]

    def run_with(self, heights):
        return pr.criterion_damping({f: (self.x, bumpy(self.x, h)) for f, h in zip((0.5, 1.0, 2.0), heights)},
                                    400, 1445)

    def test_strongly_lowered(self):
        c = self.run_with([0.5, 0.3, 0.1])
        self.assertTrue(c["lowers"] and c["strongly"] and c["holds"])
        self.assertAlmostEqual(c["reduction"], 1 - 0.1 / 0.5, delta=1e-3)

    def test_peak_gone(self):
        c = self.run_with([0.5, 0.2, 0.0])
        self.assertTrue(c["holds"])
        self.assertEqual(c["peaks"][2.0][2], 0.0)

    def test_weakly_lowered(self):
        c = self.run_with([0.5, 0.45, 0.4])
        self.assertTrue(c["lowers"])
        self.assertFalse(c["strongly"])
        self.assertFalse(c["holds"])

    def test_not_monotone(self):
        self.assertFalse(self.run_with([0.3, 0.5, 0.1])["lowers"])

    def test_no_peak_at_all(self):
        self.assertIsNone(self.run_with([0.0, 0.0, 0.0])["holds"])

    def test_table(self):
        # the table paper_report and hbm_figures print: one row per measure, the peaks (none
        # at 2 c_m here), the prominences, the reduction and both verdicts
        lines = pr.damping_table([("gone", self.run_with([0.5, 0.2, 0.0])), ("none", self.run_with([0, 0, 0]))])
        self.assertEqual(len(lines), 4)
        gone = [c.strip() for c in lines[2].strip("|").split("|")]
        self.assertEqual(gone[0], "gone")
        self.assertTrue(gone[1] == "1.5 μm at 900 r/min" and gone[3] == "no peak", gone)
        self.assertEqual((gone[5], gone[6], gone[7]), ("100 %", "yes", "yes"))
        none = [c.strip() for c in lines[3].strip("|").split("|")]
        self.assertEqual(none[1:4] + none[5:], ["no peak"] * 3 + ["–", "–", "–"])


class Windows(unittest.TestCase):
    def test_window_p2p_of_a_growing_sine(self):
        # a sine of amplitude growing 1, 2, 3 per 50 ms window: p2p 2, 4, 6
        dt = 1e-4
        t = 3.0 + np.arange(1500) * dt
        amp = 1.0 + np.floor((t - 3.0) / 0.05 + 1e-9)
        y = amp * np.sin(2 * np.pi * 1250.0 * t)          # 8 samples a period: the peaks are samples
        w = pr.window_p2p(t, y, 0.05)
        self.assertEqual(len(w), 3)
        for got, a in zip(w, (1, 2, 3)):
            self.assertAlmostEqual(got, 2 * a, delta=2 * a * 1e-3)

    def test_partial_window_dropped(self):
        t = np.arange(120) * 1e-3
        self.assertEqual(len(pr.window_p2p(t, np.sin(t * 100), 0.05)), 2)

    def test_where_in(self):
        self.assertEqual(pr.where_in(2.0, 1.0, 3.0), "inside")
        self.assertEqual(pr.where_in(0.9, 1.0, 3.0), "10.0 % below")
        self.assertEqual(pr.where_in(3.3, 1.0, 3.0), "10.0 % above")


class Summaries(unittest.TestCase):
    """read_summary / find_row on a synthetic summary.csv in the engine's layout."""

    def write(self, rows):
        d = tempfile.mkdtemp()
        cols = ["job", "speed_rpm", "bearing_clearance_um", "status", "y_p_p2p_um", "z_p_p2p_um", "period", "message"]
        with open(os.path.join(d, "summary.csv"), "w") as f:
            f.write(",".join(cols) + "\n")
            for r in rows:
                f.write(",".join(str(r.get(c, "")) for c in cols) + "\n")
        return d

    def test_speed_claim_from_a_summary(self):
        rows, j = [], 0
        for n in range(400, 4001, 200):
            for bb in (20, 0):
                amp = (1 - math.exp(-n / 1000.0)) * (2 if bb else 1)
                rows.append({"job": j, "speed_rpm": n, "bearing_clearance_um": bb, "status": "ok",
                             "y_p_p2p_um": amp, "z_p_p2p_um": amp / 20, "period": "1"})
                j += 1
        got = pr.read_summary(self.write(rows))
        self.assertEqual(pr.fnum(pr.find_row(got, speed_rpm=1000, bearing_clearance_um=0), "y_p_p2p_um"),
                         float(str(1 - math.exp(-1.0))))
        rr = [r for r in got if float(r["bearing_clearance_um"]) == 20]
        c = pr.criterion_speed([pr.fnum(r, "speed_rpm") for r in rr], [pr.fnum(r, "y_p_p2p_um") for r in rr])
        self.assertTrue(c["holds"])

    def test_failed_job_is_refused(self):
        d = self.write([{"job": 0, "speed_rpm": 400, "bearing_clearance_um": 0, "status": "solver_error",
                         "y_p_p2p_um": "", "z_p_p2p_um": "", "message": "step limit"}])
        with self.assertRaises(pr.ReportError):
            pr.read_summary(d)

    def test_missing_row_and_file(self):
        d = self.write([{"job": 0, "speed_rpm": 400, "bearing_clearance_um": 0, "status": "ok",
                         "y_p_p2p_um": 1, "z_p_p2p_um": 0.1}])
        with self.assertRaises(pr.ReportError):
            pr.find_row(pr.read_summary(d), speed_rpm=600)
        with self.assertRaises(pr.ReportError):
            pr.read_summary(os.path.join(d, "nope"))


if __name__ == "__main__":
    unittest.main(verbosity=1)
