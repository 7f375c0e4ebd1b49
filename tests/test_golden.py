"""Every number unchanged (issue 24): the golden outputs of tests/golden/golden.json, recorded from the
landed code by tests/golden/record.py, recomputed by the same cases and the same code path.

A failure names the group, the case and the key of every value that moved (the first few of
them). After a change that is meant to move numbers (a bug fixed), re-record from a clean checkout
as record.py's docstring says and name the fix in the commit.
"""

import json
import math
import re

import pytest

from golden.record import CASES, GOLDEN, NOISE, PROSE, compute, groups

#: Relative agreement asked by issue 24.
RELATIVE = 1e-10
#: Absolute floor, SI. Values that are zero in exact arithmetic (the lateral forces, slips, sideslip
#: and yaw rate of straight driving, imaginary parts of real eigenvalues) come out as rounding residue;
#: in the record the largest such residue is 1e-17 (a force in N on straight driving), the smallest
#: genuine value 1e-10 (a designed static margin), so 1e-12 separates the two and lets no real number
#: through unchecked.
ABSOLUTE = 1e-12
#: Absolute tolerance of the :data:`NOISE` keys: the scaled residual of a converged trim and the yaw
#: acceleration of a steady state (its equation's residual) are rounding residue near 1e-13 — they
#: must stay residue (below the trim tolerance 1e-9), not stay the same residue.
NOISE_ABSOLUTE = 1e-9


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text(encoding="utf-8"))["cases"]


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _curvature(radius):
    """A radius compared as its curvature 1/R: straight driving's radius is infinite (None or "inf" in
    the record) or V/r with r the rounding residue of zero (1e25 m, either sign) — all curvature 0."""
    if radius is None or radius in ("inf", "-inf"):
        return 0.0
    return radius if isinstance(radius, str) else 1.0 / radius if radius else math.inf


#: Keys added to the results after the record, None for its vehicles (the thesis's, without a
#: powertrain): what a steady state asks of the powertrain (issue 25).
ADDED = ("engine_power", "engine_power_margin", "steering_drive_power",
         # the roll model's (issue 26)
         "roll_angle", "roll_gradient", "load_transfer_ratio", "rollover_threshold", "static_stability_factor",
         "lifted_contacts",
         # a failure's nearest verified steady state (issue 29; None where there is none)
         "closest")
#: Parameters added to the parameter vector after the record, at its end (the cross slope, issue 26):
#: their sensitivities are new entries of the lists, not changes.
ADDED_PARAMETERS = ("cross_slope",)
#: Keys added to every parameter's sensitivity after the record (the static margin's, issue 26)
ADDED_SENSITIVITY_KEYS = ("static_margin",
                          # the vehicle-file key of each parameter (issue 29)
                          "key")


def _added_parameter(key: str, actual: dict) -> bool:
    """Whether ``key`` belongs to a sensitivity entry of a parameter of :data:`ADDED_PARAMETERS`."""
    head, _, tail = key.rpartition(".")
    return actual.get(f"{head}.name") in ADDED_PARAMETERS or (".parameters." in key and tail in ADDED_SENSITIVITY_KEYS)


#: A limit's V²/R was recorded as ``max_lateral_acceleration``; it is ``max_centripetal_acceleration``
#: now, and ``max_lateral_acceleration`` the body-axis a_y (issue 29: one label, one quantity)
RENAMED = {re.compile(r"(limits\.\d+\.)max_lateral_acceleration$"): r"\1max_centripetal_acceleration"}
#: keys added after the record with a value (the limits' body-axis a_y)
ADDED_VALUES = (re.compile(r"limits\.\d+\.max_lateral_acceleration$"),)


def _renamed(expected: dict) -> dict:
    out = {}
    for key, value in expected.items():
        for pattern, replacement in RENAMED.items():
            key = pattern.sub(replacement, key)
        out[key] = value
    return out


def differences(expected: dict, actual: dict) -> list[str]:
    """What differs between a recorded case and its recomputation, one line per key."""
    expected = _renamed(expected)
    actual = {key: value for key, value in actual.items()
              if key in expected or not any(pattern.fullmatch(key) for pattern in ADDED_VALUES)}
    lines = [f"{key}: recorded {expected[key]!r}, now missing" for key in expected if key not in actual]
    lines += [f"{key}: now {actual[key]!r}, not recorded" for key in actual
              if key not in expected and not (key.rpartition(".")[2] in ADDED and actual[key] is None)
              and not _added_parameter(key, actual) and ".closest." not in f".{key}"]
    for key in (key for key in expected if key in actual):
        was, now = expected[key], actual[key]
        parts = key.split(".")
        if any(part in PROSE for part in parts):
            continue  # prose quoting numbers: the reason and the numbers beside it are compared
        shown = f"recorded {was!r}, now {now!r}"
        if [part for part in parts if not part.isdigit()][-1].endswith("radius"):
            was, now = _curvature(was), _curvature(now)
        if any(part in NOISE for part in parts) and _number(was) and _number(now):
            same = abs(now - was) <= NOISE_ABSOLUTE
        elif _number(was) and _number(now) and not (isinstance(was, int) and isinstance(now, int)):
            same = math.isclose(now, was, rel_tol=RELATIVE, abs_tol=ABSOLUTE)
        else:  # strings (reasons, names, "inf"/"nan"), booleans, integers, None: identical
            same = type(now) is type(was) and now == was
        if not same:
            lines.append(f"{key}: {shown}")
    return lines


def test_the_record_holds_exactly_the_cases_defined(golden):
    recorded = {(group, name) for group, cases in golden.items() for name in cases}
    defined = {(case.group, case.name) for case in CASES}
    assert recorded == defined, (f"re-record tests/golden/golden.json (record.py): not recorded "
                                 f"{sorted(defined - recorded)}, no longer defined {sorted(recorded - defined)}")


@pytest.mark.parametrize("group", groups())
def test_golden_outputs_are_unchanged(group, golden):
    changed = {}
    for case in (case for case in CASES if case.group == group):
        lines = differences(golden[group][case.name], compute(case))
        if lines:
            changed[case.name] = lines
    report = "\n".join(f"  {name}: {len(lines)} values changed, e.g.\n" + "\n".join(f"    {line}" for line in lines[:8])
                       for name, lines in changed.items())
    assert not changed, f"{group}: {len(changed)} case(s) changed:\n{report}"


def test_the_comparison_catches_a_change():
    """The rule above can fail: a moved number, a changed reason, a lost key."""
    recorded = {"outputs.speed": 10.0, "reason": "ok", "outputs.Fy_1L": 1e-18, "message": "R = 50 m"}
    assert not differences(recorded, dict(recorded, message="R = 50.0 m", **{"outputs.Fy_1L": -3e-18}))
    assert differences(recorded, dict(recorded, **{"outputs.speed": 10.0 * (1 + 3e-10)}))
    assert differences(recorded, dict(recorded, reason="friction_limit"))
    assert differences(recorded, {k: v for k, v in recorded.items() if k != "outputs.speed"})
    assert differences({"exact": True}, {"exact": 1})
    straight = {"radius": 1.18e25, "outputs.radius": "inf", "spec.radius": None}
    assert not differences(straight, {"radius": -1.07e25, "outputs.radius": 6e24, "spec.radius": "inf"})
    assert differences({"limits.0.tightest_radius": 14.03}, {"limits.0.tightest_radius": 14.03 * (1 + 1e-9)})
