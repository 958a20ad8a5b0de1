"""The paper's result tables (section 7) and ours, side by side.

PAPER_TABLES holds the numbers of the paper's Tables 2, 3 and 4 (leader
position-error statistics of the four tracking controllers), copied from
section 7.1 as printed. The paper labels the variance column "(m)"; a
variance is in m^2.
"""

import math
import re

# Row order and wording of the paper's tables.
CONTROLLER_ROWS = (
    ("approximate_linearization", "Approximate linearized"),
    ("cascaded", "Cascaded systems controller"),
    ("error_model", "Linearization of corresponding error model"),
    ("dynamic_feedback", "Full state linearized via dynamic feedback"),
)

# Table -> (trajectory, {controller: (mean [m], standard deviation [m], variance [m^2])}).
PAPER_TABLES = {
    "table2": ("Eq. (44): x_d = 10 sin(t/20), y_d = 10 sin(t/40)", {
        "approximate_linearization": (0.1622, 0.7746, 0.6001),
        "cascaded": (0.5154, 0.6758, 0.4568),
        "error_model": (3.3460, 2.9895, 8.9369),
        "dynamic_feedback": (0.0192, 0.0410, 0.00017),
    }),
    "table3": ("Eq. (45): x_d = t, y_d = 10 sin(t)", {
        "approximate_linearization": (0.2808, 0.2619, 0.0686),
        "cascaded": (0.6908, 0.6538, 0.4274),
        "error_model": (1.0406, 0.8041, 0.6465),
        "dynamic_feedback": (0.2265, 0.6846, 0.4687),
    }),
    "table4": ("Eq. (46): x_d = 10 cos(t/20), y_d = 10 sin(t/20)", {
        "approximate_linearization": (0.9627, 2.4787, 6.1438),
        "cascaded": (9.7688, 0.7949, 0.6319),
        "error_model": (11.3544, 1.3286, 1.7651),
        "dynamic_feedback": (1.0957, 2.8231, 7.9700),
    }),
}

# What the paper's text says of each figure (section 7.2, 7.3): the figure's
# subject and whether the error was driven to zero ("yes", "no", or None when
# the paper does not say).
PAPER_FIGURES = {
    5: ("leader, dynamic feedback, Eq. (44): path and error norm", None),
    6: ("leader, dynamic feedback, Eq. (45)", None),
    7: ("leader, approximate linearization and cascaded, Eq. (46)", None),
    8: ("leader, error model and dynamic feedback, Eq. (46)", None),
    9: ("SBC formation, Eq. (44)", "yes"),
    10: ("SBC formation, Eq. (46)", "yes"),
    11: ("SBC formation, Eq. (46), bearing switch of Eq. (48)", "yes"),
    12: ("SSC formation, Eq. (44)", "yes"),
    13: ("SSC formation, Eq. (46)", "yes"),
    14: ("smooth time-varying posture, goal (0, 0)", "yes"),
    15: ("smooth time-varying posture, goal (-10, 10)", "yes"),
    16: ("polar coordinates posture, goal (0, 0)", None),
    17: ("polar coordinates posture, goal (-10, 10)", "no"),
    18: ("dynamic feedback posture, goal (0, 0)", "yes"),
    19: ("dynamic feedback posture, goal (-10, 10)", "yes"),
    20: ("SBC formation, posture leader", "yes"),
}
# The paper's text cites Fig. 19 for the polar controller's failure at
# (-10, 10); by the captions that is Fig. 17.


def canonical_controller(name):
    """Maps a tracking controller's name (summary.json or file name) to a table row key."""
    n = (name or "").lower()
    if "approx" in n:
        return "approximate_linearization"
    if "cascad" in n:
        return "cascaded"
    if "error" in n:
        return "error_model"
    if "dynamic" in n:
        return "dynamic_feedback"
    return None


def table_of(scenario_name):
    """'table2_eq44_cascaded' -> 'table2'; None for other scenarios."""
    m = re.match(r"(table[234])_", scenario_name)
    return m.group(1) if m else None


def figure_of(scenario_name):
    """'fig11_sbc_eq46_bearing_switch' -> 11; None for other scenarios."""
    m = re.match(r"fig(\d+)_", scenario_name)
    return int(m.group(1)) if m else None


def paper_inconsistencies(table):
    """Rows of a paper table whose variance is not the square of its standard deviation."""
    rows = []
    for key, (_, std, var) in PAPER_TABLES[table][1].items():
        if not math.isclose(std * std, var, rel_tol=0.02, abs_tol=5e-5):
            rows.append((key, std, var))
    return rows


def fmt(value, digits=4):
    """A statistic as the paper prints it: 4 decimals; small values with 2 significant digits."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a" if value is None else str(value)
    if value != 0 and abs(value) < 10 ** -(digits - 1):
        return f"{value:.2g}"
    return f"{value:.{digits}f}"
