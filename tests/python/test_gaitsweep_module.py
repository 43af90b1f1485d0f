"""The Python module against the CLI on the same model file (run by CTest with the build's
module on PYTHONPATH and GAITSWEEP_MODEL / GAITSWEEP_CLI set)."""

import json
import os
import subprocess
import unittest

import numpy as np

import gaitsweep

MODEL = os.environ["GAITSWEEP_MODEL"]
CLI = os.environ["GAITSWEEP_CLI"]


def cli_json(*args):
    out = subprocess.run([CLI, *args, "--json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


class ModuleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = gaitsweep.load(MODEL)

    def test_predict_returns_numpy_arrays_equal_to_the_cli(self):
        r = self.model.predict(0.5, 0.7)
        self.assertEqual(set(r), {"p", "z", "w"})
        for key in "pzw":
            self.assertIsInstance(r[key], np.ndarray)
            self.assertEqual(r[key].dtype, np.float64)
        info = self.model.info
        self.assertEqual((r["p"].size, r["z"].size, r["w"].size), (info["p_dim"], info["z_dim"], info["w_dim"]))
        c = cli_json("predict", "--model", MODEL, "--ks", "0.5", "--kt", "0.7")
        for key in "pzw":
            np.testing.assert_array_equal(r[key], np.array(c[key]))

    def test_info_and_range(self):
        info = self.model.info
        self.assertIn(info["cost"], ("velocity", "torque"))
        self.assertGreaterEqual(info["train_samples"], 2)
        ks, kt = info["ks"], info["kt"]
        self.assertTrue(self.model.in_range(0.5 * (ks[0] + ks[1]), 0.5 * (kt[0] + kt[1])))
        self.assertFalse(self.model.in_range(ks[1] + 0.5, kt[0]))

    def test_polish_is_dense_feasible_and_matches_the_cli(self):
        s = self.model.polish(0.5, 0.7)
        self.assertTrue(s["success"], s["status"])
        self.assertEqual(s["status"], "success")
        self.assertLessEqual(s["max_violation_dense"], 1e-3)
        self.assertGreater(s["polish_iterations"], 0)
        self.assertGreater(s["polish_seconds"], 0.0)
        self.assertTrue(np.isfinite(s["cost"]))
        # The plain prediction is not dense-feasible; the polish is, at a nearby cost.
        c = cli_json("predict", "--model", MODEL, "--ks", "0.5", "--kt", "0.7", "--score", "--polish")
        self.assertGreater(c["predicted_max_violation_dense"], s["max_violation_dense"])
        self.assertAlmostEqual(c["cost"], s["cost"], places=9)
        self.assertEqual(c["polish_iterations"], s["polish_iterations"])

    def test_a_failed_polish_says_so_and_falls_back_on_request(self):
        s = self.model.polish(0.5, 0.7, max_iterations=1, second_try=False)
        self.assertFalse(s["success"])
        self.assertEqual(s["status"], "max_iterations")
        self.assertEqual(s["tries"], 1)
        self.assertFalse(s["fell_back"])
        t = self.model.polish(0.5, 0.7, max_iterations=1)  # the second try rescues it
        self.assertTrue(t["success"], t["status"])
        self.assertEqual(t["tries"], 2)
        self.assertLessEqual(t["max_violation_dense"], 1e-3)
        f = self.model.polish(0.5, 0.7, fallback=True, max_iterations=1, second_try=False)
        self.assertTrue(f["fell_back"])
        self.assertTrue(f["success"], f["status"])
        self.assertLessEqual(f["max_violation_dense"], 1e-3)
        self.assertGreater(f["polish_iterations"], s["polish_iterations"])

    def test_the_sqp_and_ipopt_polish_reach_the_same_gait(self):
        # The model's cost is the velocity cost, so auto is the SQP; ipopt alone lands on the
        # same dense-feasible optimum, at more iterations.
        self.assertEqual(self.model.info["cost"], "velocity")
        a = self.model.polish(0.5, 0.7)
        s = self.model.polish(0.5, 0.7, method="sqp")
        i = self.model.polish(0.5, 0.7, method="ipopt")
        self.assertEqual(a["method"], "sqp")
        self.assertEqual(s["method"], "sqp")
        self.assertEqual(s["sqp_stop"], "")
        self.assertEqual(i["method"], "ipopt")
        for r in (s, i):
            self.assertTrue(r["success"], r["status"])
            self.assertLessEqual(r["max_violation_dense"], 1e-3)
        self.assertAlmostEqual(a["cost"], s["cost"], places=12)
        self.assertLess(abs(s["cost"] / i["cost"] - 1.0), 5e-3)
        self.assertLess(s["polish_iterations"], i["polish_iterations"])
        c = cli_json("predict", "--model", MODEL, "--ks", "0.5", "--kt", "0.7", "--polish", "--polish-method", "ipopt")
        self.assertEqual(c["polish_method"], "ipopt")
        self.assertAlmostEqual(c["cost"], i["cost"], places=9)
        with self.assertRaises(ValueError) as e:
            self.model.polish(0.5, 0.7, method="newton")
        self.assertIn("newton", str(e.exception))
        # cost_rise=-1: Ipopt polishes every SQP polish too, and the cheaper of the two is kept.
        both = self.model.polish(0.5, 0.7, method="sqp", cost_rise=-1)
        self.assertEqual(both["sqp_stop"], "cost_rise")
        self.assertTrue(both["success"], both["status"])
        self.assertAlmostEqual(both["cost"], min(s["cost"], i["cost"]), places=9)
        with self.assertRaises(ValueError) as e:
            self.model.polish(0.5, 0.7, cost_rise=-2)
        self.assertIn("cost_rise", str(e.exception))

    def test_bad_input_raises_named_errors(self):
        with self.assertRaises(gaitsweep.ModelFileError) as e:
            gaitsweep.load(CLI)  # an executable, not a model file
        self.assertIn(CLI, str(e.exception))
        with self.assertRaises(ValueError):
            self.model.polish(0.5, 0.7, max_iterations=0)
        with self.assertRaises(TypeError):
            self.model.predict("wide", 0.7)
        for ks, kt in ((float("nan"), 0.7), (0.5, 5.0), (-1.0, 0.7)):
            with self.assertRaises(ValueError):
                self.model.predict(ks, kt)
            with self.assertRaises(ValueError):
                self.model.polish(ks, kt)

    def test_walk_is_the_planned_walk_in_the_world(self):
        steps = [(0.4, 0.8), (0.4, 0.8), (0.6, 0.7), (0.5, 0.75)]
        w = self.model.walk(steps)
        n = w["t"].size
        self.assertEqual(w["q"].shape, (n, 6))
        self.assertEqual(w["tau"].shape, (n, 6))
        self.assertEqual(w["base"].shape, (n, 3))
        self.assertEqual([s["blended"] for s in w["steps"]], [False, False, True, True])
        self.assertEqual([s["stance_leg"] for s in w["steps"]], [0, 1, 0, 1])
        self.assertAlmostEqual(w["steps"][2]["x0_m"], 0.4)
        self.assertTrue(np.all(np.diff(w["t"]) >= 0.0))
        self.assertEqual(w["warnings"], [])
        # In the world and in the URDF's joint order the motion is continuous across every switch.
        for k in range(1, 4):
            end = np.flatnonzero(w["step"] == k - 1)[-1]
            start = np.flatnonzero(w["step"] == k)[0]
            self.assertAlmostEqual(w["t"][end], w["t"][start], places=12)
            np.testing.assert_allclose(w["q"][end], w["q"][start], atol=1e-9)
            np.testing.assert_allclose(w["qd"][end], w["qd"][start], atol=1e-8)
            # The base is re-rooted at the new stance foot, which the gait put at (k_s / 2, 0) only
            # up to its own placement error (a prediction's: measured 0.4 mm–1 cm on this model).
            np.testing.assert_allclose(w["base"][end], w["base"][start], atol=0.02)
            self.assertAlmostEqual(w["base"][end, 2], w["base"][start, 2], places=9)
        # The planned ZMP stays near the feet: between the rear heel and the front toe.
        self.assertTrue(np.all(w["zmp"] > -0.3) and np.all(w["zmp"] < w["steps"][-1]["x0_m"] + 0.6))
        self.assertGreater(w["base"][-1, 0], w["base"][0, 0] + 0.5)
        # Without the blend the switch jumps.
        jump = self.model.walk(steps, blend=False)
        end = np.flatnonzero(jump["step"] == 1)[-1]
        self.assertGreater(np.abs(jump["q"][end] - jump["q"][end + 1]).max(), 1e-3)

    def test_walk_checks_its_steps(self):
        lo, hi = self.model.info["ks"]
        w = self.model.walk([(0.4, 0.8), (hi + 0.1, 0.8)])
        self.assertEqual(len(w["warnings"]), 1)
        self.assertIn("step 1", w["warnings"][0])
        with self.assertRaisesRegex(ValueError, "step 1 .*--strict refuses"):
            self.model.walk([(0.4, 0.8), (hi + 0.1, 0.8)], strict=True)
        with self.assertRaisesRegex(ValueError, "step 1 \\(ks 0.4 m, kt 0 s\\): the step time must be positive"):
            self.model.walk([(0.4, 0.8), (0.4, 0.0)])
        with self.assertRaisesRegex(ValueError, "no step"):
            self.model.walk([])


if __name__ == "__main__":
    unittest.main()
