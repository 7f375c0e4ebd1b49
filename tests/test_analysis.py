"""The studies of analysis/ run in their quick mode, write the documented CSV columns, and the
thesis claims that hold for the default parameters are asserted from their output."""

import csv
import json

import pytest

from analysis import common, constant_radius, driveline, gains, sprocket


def read(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def quick_findings(tmp_path_factory):
    """The quick findings run (every study once, in quick mode), its folder and its summary: the
    studies' tests read their tables and summaries from it, so each study runs once."""
    from analysis import findings

    folder = tmp_path_factory.mktemp("findings")
    committed = findings.ROOT / "FINDINGS.md"
    before = committed.read_bytes()
    code = findings.main(["--out", str(folder), "--quick"])
    assert committed.read_bytes() == before, "a quick run must not rewrite the committed findings"
    return code, folder, json.loads((folder / "findings_summary.json").read_text())


@pytest.fixture(scope="module")
def out(quick_findings):
    return quick_findings[1]


def study(quick_findings, name):
    """The summary the quick findings run holds for one study (as its own summary file has it)."""
    summary = quick_findings[2][name]
    assert json.loads((quick_findings[1] / f"{name}_summary.json").read_text()) == summary
    return summary


@pytest.fixture(scope="module")
def constant(quick_findings, out):
    return study(quick_findings, "constant_radius"), read(out / "constant_radius.csv")


def test_constant_radius_csv_and_claims(constant, out):
    summary, rows = constant
    assert list(rows[0]) == constant_radius.COLUMNS
    assert len(rows) == 5 * 3 * len(constant_radius.speeds(True))
    for png in ("constant_radius_by_vehicle.png", "constant_radius_compared.png", "constant_radius_sideslip.png"):
        assert (out / png).stat().st_size > 10_000

    def sigma(vehicle, radius, speed):
        row = next(r for r in rows if r["vehicle"] == vehicle and float(r["radius"]) == radius
                   and float(r["speed"]) == speed)
        return float(row["steering_input"])

    # claim 3: SSWV and 6RWTV need identical inputs; claim 4: 10 < 8 < 6 road wheels
    for radius in constant_radius.RADII:
        for speed in (3.0, 7.0, 10.0):
            assert sigma("sswv", radius, speed) == sigma("6rwtv", radius, speed)
            assert sigma("10rwtv", radius, speed) < sigma("8rwtv", radius, speed) < sigma("6rwtv", radius, speed)
    # claims 1 and 2 at 15 and 100 m: the ASWV's delta grows with speed, the skid steerers' sigma falls
    assert summary["aswv"]["100"]["input_high_speed"] > summary["aswv"]["100"]["input_low_speed"]
    for vehicle in ("sswv", "6rwtv", "8rwtv", "10rwtv"):
        for radius in ("15", "100"):
            assert summary[vehicle][radius]["input_high_speed"] < summary[vehicle][radius]["input_low_speed"]


def test_driveline_study_quick_writes_the_documented_output(quick_findings, out):
    summary = study(quick_findings, "driveline")
    radius_rows, tightest_rows = read(out / "driveline_radius.csv"), read(out / "driveline_tightest.csv")
    assert list(radius_rows[0]) == driveline.RADIUS_COLUMNS
    assert list(tightest_rows[0]) == driveline.TIGHTEST_COLUMNS
    assert len(radius_rows) == 2 * len(driveline.RADII) * len(driveline.speeds(True))
    assert len(tightest_rows) == 2 * len(driveline.tightest_speeds(True))
    for png in ("driveline_understeer.png", "driveline_tightest.png"):
        assert (out / png).stat().st_size > 10_000
    for row in radius_rows:
        assert row["success"] == "1"
        if row["driveline"] == "locked":
            assert float(row["differential_1"]) == 0.0
    # the open ASWV needs less steer on 100 m at every reported speed, and both understeer there
    for speed, ratio in summary["steer_angle_open_over_locked"]["radius_100m"].items():
        assert ratio < 0.7
    assert summary["open"]["radius_100m"]["steer_grows_with_speed"]
    assert summary["locked"]["radius_100m"]["steer_grows_with_speed"]
    # the tightest stable radius grows with speed; open differentials reach tighter at 3 m/s
    for name in ("locked", "open"):
        radii = [float(r["radius"]) for r in tightest_rows if r["driveline"] == name]
        assert radii == sorted(radii)
    assert summary["tightest_radius_open_over_locked"]["3"] < 0.6


def test_gains_csv_and_behaviour(quick_findings, out):
    summary = study(quick_findings, "gains")
    rows = read(out / "gains.csv")
    assert list(rows[0]) == gains.COLUMNS and len(rows) == 5 * len(gains.speed_inputs(True))
    for row in rows:
        if row["success"] == "1":
            assert float(row["yaw_rate_gain"]) == pytest.approx(float(row["yaw_rate"]) / 0.1, rel=1e-12)
    # claim 6: the skid steerers' curvature gain rises with speed (oversteer), the ASWV's falls
    assert summary["aswv"]["curvature_gain_change"] < 0
    for vehicle in ("sswv", "6rwtv", "8rwtv", "10rwtv"):
        assert summary[vehicle]["curvature_gain_change"] > 0.2


def test_exponent_variant(quick_findings, out):
    summary = study(quick_findings, "exponent")
    rows = read(out / "exponent_radius.csv")
    assert {r["vehicle"] for r in rows} == {"aswv", "aswv_12_10.7_9.4"}
    # at 100 m the variant needs less steer at high speed than at low speed; the default more
    assert summary["radius_100m"]["aswv_12_10.7_9.4"]["delta_high_deg"] < summary["radius_100m"]["aswv_12_10.7_9.4"]["delta_low_deg"]
    assert summary["radius_100m"]["aswv"]["delta_high_deg"] > summary["radius_100m"]["aswv"]["delta_low_deg"]


def test_sprocket_csv_and_claims(quick_findings, out):
    from handling.trim import Trimmer

    summary = study(quick_findings, "sprocket")
    rows = read(out / "sprocket.csv")
    radii, speeds = sprocket.grid(True)
    assert list(rows[0]) == sprocket.COLUMNS and len(rows) == 3 * len(radii) * len(speeds)
    for vehicle in ("6rwtv", "8rwtv", "10rwtv"):
        for speed in speeds:
            s = summary[vehicle][str(speed)]
            assert s["inner_torque_near_15m"] < 0                 # the inner sprocket brakes at 15 m
            assert s["outer_torque_tight"] > 5 * s["outer_torque_wide"]   # torque grows as the radius falls
            assert s["mu_t_monotone_falling_with_radius"]         # mu_t falls with radius
            # claim 9's radius below which the inner sprocket brakes is bisected to BRAKE_TOLERANCE: the
            # inner torque of trims a tolerance either side of it has either sign
            below, tol = s["inner_brakes_below_radius"], sprocket.BRAKE_TOLERANCE
            trimmer = Trimmer(common.thesis(vehicle))
            assert sprocket.inner_torque(trimmer, below - tol, speed) < 0 <= sprocket.inner_torque(trimmer, below + tol,
                                                                                                  speed)
        assert summary[vehicle]["mu_t_at_50m_falls_with_speed"]
    # the independent bisection (6RWTV, 2 m/s): 662.0 m, where the 100-radius grid had read 658 m
    assert summary["6rwtv"]["2.0"]["inner_brakes_below_radius"] == pytest.approx(662.0, abs=0.05)
    # a track's power is its thrust times its speed: P = (T / r_s) V_track, each side
    for row in rows:
        if row["success"] == "1":
            for side in ("inner", "outer"):
                thrust = float(row[f"torque_{side}"]) / 0.30
                assert float(row[f"power_{side}"]) == pytest.approx(thrust * float(row[f"track_speed_{side}"]),
                                                                    rel=1e-12, abs=1e-9)


def test_point_turn_study(quick_findings, out):
    from analysis import point_turn

    summary = study(quick_findings, "point_turn")
    rows = read(out / "point_turn.csv")
    assert list(rows[0]) == point_turn.COLUMNS and len(rows) == 4
    for row in rows:
        assert row["success"] == "1"
        assert float(row["yaw_rate_simulated"]) == pytest.approx(float(row["yaw_rate_trimmed"]), rel=5e-9)
        assert abs(float(row["max_abs_u"])) < 1e-9 and float(row["normal_load_spread"]) < 1e-3
    assert summary["sswv"]["7.0"]["yaw_rate_simulated"] == summary["6rwtv"]["7.0"]["yaw_rate_simulated"]


def test_findings_regenerate_every_claim(quick_findings):
    code, folder, _ = quick_findings
    assert code == 0
    text = (folder / "FINDINGS.md").read_text()
    assert "(quick grid)" in text
    for number in range(1, 10):
        assert f"\n## {number}. " in text
    assert text.count("**") >= 18          # a verdict per claim
    assert "n/a" not in text.split("## 5.")[1].split("## 6.")[0]
    assert (folder / "stability_report.md").exists()


def test_force_law_study(quick_findings, out):
    from analysis import force_laws

    summary = study(quick_findings, "force_laws")
    rows = read(out / "force_laws_100m.csv")
    assert list(rows[0]) == ["law", "vehicle", "speed", "success", "steering_input"]
    assert len(rows) == len(force_laws.LAWS) * 5 * 4
    # Kitano's law with E1 = peak mu and E2 = E is the flexible pad, to the last digit
    assert summary["100m"]["kitano"] == summary["100m"]["flexible_pad"]
    # without saturation the skid steerers do not oversteer: the pad's combined slip does it
    for vehicle in ("sswv", "8rwtv", "10rwtv"):
        assert summary["100m"]["linear"][vehicle]["relative_change"] > 0
        assert summary["100m"]["flexible_pad"][vehicle]["relative_change"] < 0
    assert summary["15m"]["coulomb"]["speeds_solved"] == summary["15m"]["flexible_pad"]["speeds_solved"]


def test_soft_ground_study_writes_its_tables_and_the_claims_follow_from_them(quick_findings):
    """The soft-ground study in quick mode (as the quick findings run ran it): its CSV rows agree
    with single trims, the traction table's drawbar pull is tractive effort minus motion
    resistance, and the findings' soft-ground statements are what the rows say."""
    from analysis import findings, soft_ground
    from handling.trim import Trimmer

    _, tmp_path, data = quick_findings
    summary = data["soft_ground"]
    turns = read(tmp_path / "soft_ground_turns.csv")
    assert len(turns) == len(soft_ground.GROUNDS) * 5 * len(soft_ground.RADII) * 4
    row = next(r for r in turns if r["vehicle"] == "10rwtv" and r["ground"] == "sandy_loam" and r["radius"] == "15.0"
               and r["speed"] == "4.0")
    single = Trimmer(soft_ground.on_ground("10rwtv", "sandy_loam")).solve(radius=15.0, speed=4.0).check()
    assert float(row["steering_input"]) == pytest.approx(single.steering_input, rel=1e-12)
    for r in read(tmp_path / "soft_ground_traction.csv"):
        assert float(r["drawbar_pull"]) == pytest.approx(float(r["tractive_effort"]) - float(r["compaction_resistance"]),
                                                         rel=1e-12, abs=1e-9)
    for name in ("soft_ground_steering.png", "soft_ground_traction.png", "soft_ground_torques_15m.png"):
        assert (tmp_path / name).stat().st_size > 20_000
    shear = data["soft_ground_shear"]
    text = "\n".join(findings._soft_ground_lines(summary, shear))
    ordered = summary["less_steering_with_more_road_wheels"]
    assert f"{ordered['dry_sand']['ordered']} of {ordered['dry_sand']['points']} points on dry sand" in text
    sand = summary["turns"]["dry_sand"]["8rwtv"]["100m"]["trend"]
    assert f"8RWTV {summary['turns']['dry_sand']['8rwtv']['15m']['trend']} / {sand} (" in text
    # the shear variants: the stated changes of sigma are those of single trims
    trimmer = Trimmer(soft_ground.on_ground("8rwtv", "dry_sand"))
    ends = [trimmer.solve(radius=100.0, speed=v).check().steering_input for v in (shear["speeds"][0], shear["speeds"][-1])]
    assert f"{100 * (ends[1] - ends[0]) / ends[0]:+.1f} % as shipped" in text


def test_powertrain_study_writes_its_tables_and_its_claims_follow(quick_findings, out):
    """The powertrain study in quick mode: every envelope point with the powertrain is at least as
    wide as the thesis's; the brake takes the inner track's power and the braked drive needs more
    engine power for the same steady state; the findings' section renders from the summary."""
    from analysis import findings, powertrain

    data = study(quick_findings, "powertrain")
    rows = read(out / "powertrain_envelope.csv")
    assert list(rows[0]) == powertrain.ENVELOPE_COLUMNS
    for name in ("aswv", "8rwtv"):
        shipped, bare = data["envelopes"][name]["shipped"], data["envelopes"][name]["thesis"]
        assert [p["speed"] for p in shipped] == [p["speed"] for p in bare]
        assert all(a["radius"] >= b["radius"] * (1 - 1e-9) for a, b in zip(shipped, bare))
    for name, cases in data["steering"].items():
        for row in cases:
            if row["engine_braked"] is not None:
                assert row["brake_power"] == pytest.approx(-row["power_inner"], rel=1e-12)
                assert row["engine_braked"] > row["engine_regenerative"]
    text = "\n".join(findings.powertrain_lines(data))
    assert "the powertrain and the steering lock" in text and "steering drive" in text


def test_rollover_study_writes_its_tables_and_its_claims_follow(quick_findings, out):
    """The rollover study in quick mode: every threshold below the rigid t/(2h) and falling with the
    CG height; a turn that rollover ends has every wheel of one side lifted (LTR = 1) and one the
    ground ends less; the share's stability factors are those of the analyser; the findings' section
    renders from the summary."""
    from analysis import findings, rollover
    from handling.stability import StabilityAnalyser

    data = study(quick_findings, "rollover")
    thresholds = read(out / "rollover_threshold.csv")
    assert list(thresholds[0]) == rollover.THRESHOLD_COLUMNS
    for name in common.VEHICLES:
        rows = [r for r in thresholds if r["vehicle"] == name]
        values = [float(r["rollover_threshold"]) for r in rows]
        assert all(float(r["rollover_threshold"]) < float(r["static_stability_factor"]) for r in rows)
        assert values == sorted(values, reverse=True)
    limits_rows = read(out / "rollover_limits.csv")
    ended = [r for r in limits_rows if r["limited_by"] == "rollover"]
    assert ended and all(float(r["load_transfer_ratio"]) == pytest.approx(1.0, abs=1e-6) for r in ended)
    assert all(float(r["load_transfer_ratio"]) < 1 - 1e-6 for r in limits_rows
               if r["limited_by"] in ("friction", "wheel_spin"))
    share = read(out / "rollover_share.csv")
    row = next(r for r in share if r["ground"] == "firm" and float(r["front_share"]) == 1.0)
    again = StabilityAnalyser(rollover.shared(1.0, "firm")).at_trim(radius=60.0, speed=10.0, sensitivities=False)
    assert float(row["stability_factor"]) == pytest.approx(again.stability_factor, rel=1e-9)
    text = "\n".join(findings.rollover_lines(data))
    assert "roll on the suspensions and rollover" in text and f"{100 * data['share']['firm']['change']:+.1f} %" in text
    assert (out / "rollover.png").stat().st_size > 20_000


def test_the_studies_show_their_progress_on_a_terminal_only(capsys):
    """analysis.common.progress: the items unchanged, a tqdm bar on stderr where it is a terminal (the
    findings' run over its studies, the lane changes over their vehicles); silent when captured."""
    bar = common.progress(["a", "b"], "studies")
    assert list(bar) == ["a", "b"] and bar.disable
    assert capsys.readouterr().err == ""
