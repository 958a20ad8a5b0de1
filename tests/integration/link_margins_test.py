#!/usr/bin/python3
"""Unit tests of scripts/plotlib/margins.py, the formulas scripts/link-study
compares its runs with: each against a direct computation (roots of the
characteristic polynomial, a simulation of the loss process, the geometry of
a line and a circle)."""
import math
import os
import random
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.environ.get("PICONET_SOURCE_DIR",
                                               os.path.join(os.path.dirname(__file__), "..", "..")),
                                "scripts"))
from plotlib import margins  # noqa: E402


def spectral_radius(k, dt, m):
    """Largest |z| of z^(m+1) - z^m + k dt = 0: e_(n+1) = e_n - k dt e_(n-m)."""
    coeffs = [1.0, -1.0] + [0.0] * (m - 1) + [k * dt] if m > 0 else [1.0, -1.0 + k * dt]
    return max(abs(np.roots(coeffs)))


class DataAge(unittest.TestCase):
    def test_ceil_of_hops_times_delay(self):
        self.assertEqual(margins.data_age(0.0, 0.005), 0.0)
        self.assertAlmostEqual(margins.data_age(0.0125, 0.005), 0.015)
        self.assertAlmostEqual(margins.data_age(0.0125, 0.005, hops=2), 0.025)
        self.assertAlmostEqual(margins.data_age(0.05, 0.005), 0.05)  # a whole multiple
        self.assertAlmostEqual(margins.data_age(0.0501, 0.005), 0.055)
        with self.assertRaises(ValueError):
            margins.data_age(-1, 0.005)

    def test_delayed_ages_as_the_model_rounds(self):
        # Between multiples of dt every state is ceil(h tau / dt) steps old ...
        ages, first = margins.delayed_ages(0.0125, 0.005, 2000, [1])
        self.assertEqual(first, 3)
        self.assertTrue(np.allclose(ages, 0.015, atol=1e-12))
        # ... at a multiple, rounding of t_j + tau puts some one step later:
        ages, _ = margins.delayed_ages(0.05, 0.005, 50265, [1])
        self.assertTrue(set(np.round(ages / 0.005).astype(int)) <= {10, 11})
        # the mean leader --local measured for fig12_ssc_eq44 under delay 0.05 s
        self.assertAlmostEqual(ages.mean(), 0.05111638411333538, places=12)
        # a relayed state: two additions of the delay; the oldest followed counts
        both, _ = margins.delayed_ages(0.0125, 0.005, 2000, [1, 2])
        relayed, _ = margins.delayed_ages(0.0125, 0.005, 2000, [2])
        self.assertTrue(np.array_equal(both, relayed))
        self.assertGreaterEqual(relayed.min(), 0.025 - 1e-12)

    def test_stale_margin(self):
        self.assertAlmostEqual(margins.stale_margin(0.2, 0.005), 0.2)
        self.assertAlmostEqual(margins.stale_margin(0.2, 0.005, hops=2), 0.1)
        self.assertAlmostEqual(margins.stale_margin(0.052, 0.01), 0.05)
        # the supremum: data_age at the margin is fresh, one step beyond is not
        for stale, dt, h in ((0.2, 0.005, 1), (0.2, 0.005, 2), (0.05, 0.01, 2), (0.13, 0.02, 1)):
            tau = margins.stale_margin(stale, dt, h)
            self.assertLessEqual(margins.data_age(tau, dt, h), stale + 1e-12)
            self.assertGreater(margins.data_age(tau + dt / (2 * h), dt, h), stale)


class DelayedLoop(unittest.TestCase):
    def test_condition_against_the_roots(self):
        for k, dt in ((1.0, 0.005), (1.0, 0.05), (3.0, 0.01), (0.5, 0.2)):
            for m in (0, 1, 2, 5, 20, 100):
                bound = 2 * math.sin(math.pi / (2 * (2 * m + 1)))
                if abs(k * dt - bound) < 1e-6:
                    continue
                self.assertEqual(margins.delayed_loop_stable(k, dt, m),
                                 spectral_radius(k, dt, m) < 1.0, (k, dt, m))

    def test_margin_is_the_last_stable_age(self):
        for k, dt in ((1.0, 0.005), (1.0, 0.05), (2.0, 0.01), (1.0, 0.5)):
            margin = margins.delayed_loop_margin(k, dt)
            m = round(margin / dt)
            self.assertTrue(margins.delayed_loop_stable(k, dt, m))
            self.assertFalse(margins.delayed_loop_stable(k, dt, m + 1))
            self.assertLess(spectral_radius(k, dt, m), 1.0)
            self.assertGreater(spectral_radius(k, dt, m + 1), 1.0)
        self.assertIsNone(margins.delayed_loop_margin(1.0, 2.5))  # k dt >= 2: not even m = 0
        self.assertEqual(margins.delayed_loop_margin(1.0, 1.5), 0.0)

    def test_tends_to_the_continuous_margin(self):
        self.assertAlmostEqual(margins.continuous_delay_margin(1.0), math.pi / 2)
        self.assertAlmostEqual(margins.continuous_delay_margin(2.0), math.pi / 4)
        for k in (0.5, 1.0, 4.0):
            self.assertAlmostEqual(margins.delayed_loop_margin(k, 1e-5),
                                   margins.continuous_delay_margin(k), delta=2e-4)
            self.assertLess(margins.delayed_loop_margin(k, 0.01),
                            margins.continuous_delay_margin(k))


class Loss(unittest.TestCase):
    def test_one_path_is_geometric(self):
        for q in (0.0, 0.1, 0.5, 0.9):
            self.assertAlmostEqual(margins.mean_age_under_loss(0.01, [q]), 0.01 * q / (1 - q))
        self.assertAlmostEqual(margins.mean_age_under_loss(0.01, [0.5], base_steps=3), 0.04)
        self.assertAlmostEqual(margins.path_loss(0.3, 0.3), 0.51)
        with self.assertRaises(ValueError):
            margins.mean_age_under_loss(0.01, [1.0])

    def test_oldest_of_two_against_a_simulation(self):
        rng = random.Random(5)
        q1, q2 = 0.3, margins.path_loss(0.3, 0.3)
        g1 = g2 = 0
        total, n = 0, 200000
        for _ in range(n):
            g1 = 0 if rng.random() >= q1 else g1 + 1
            g2 = 0 if rng.random() >= q2 else g2 + 1
            total += max(g1, g2)
        self.assertAlmostEqual(total / n * 0.005, margins.mean_age_under_loss(0.005, [q1, q2]),
                               delta=0.02 * margins.mean_age_under_loss(0.005, [q1, q2]))


class Lag(unittest.TestCase):
    def test_line_and_circle(self):
        t = np.linspace(0.0, 50.0, 10001)
        tk, lag = margins.lag_error(t, 2.0 + 0.6 * t, -1.0 + 0.8 * t, 1.5)
        self.assertAlmostEqual(tk[0], 1.5)
        self.assertTrue(np.allclose(lag, 1.5, atol=1e-9))  # speed 1 m/s times the age
        r, w, a = 10.0, 0.05, 2.0
        _, lag = margins.lag_error(t, r * np.cos(w * t), r * np.sin(w * t), a)
        self.assertTrue(np.allclose(lag, 2 * r * math.sin(w * a / 2), rtol=1e-5))


if __name__ == "__main__":
    unittest.main()
