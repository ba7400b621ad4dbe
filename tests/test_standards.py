"""The standards' class tables (half-open intervals at the published rounding step, one answer for every
pressure) and the graduation checks of a pressure profile from B upward."""

import numpy as np
import pytest

from compfem import standards
from compfem.standards import ALL_STANDARDS, STANDARDS, check_all
from compfem.errors import InputError

PRESSURES_MMHG = np.round(np.arange(0, 10001) * 0.01, 2)  # 0 to 100 mmHg in steps of 0.01


@pytest.mark.parametrize("key", list(STANDARDS))
def test_every_pressure_gets_exactly_one_answer(key):
    std = STANDARDS[key]
    names = list(std.classes_mmhg)
    lowest = std.classes_mmhg[names[0]][0]
    for p in PRESSURES_MMHG:
        holding = [n for n, (low, high) in std.classes_mmhg.items() if low <= p and (high is None or p < high)]
        assert len(holding) <= 1, (key, p, holding)  # intervals never overlap
        answer = std.classify(p)
        assert isinstance(answer, str) and answer
        if holding:
            assert answer == holding[0] == std.compression_class(p)
        elif p < lowest:
            assert answer == f"below {names[0]}" and std.compression_class(p) is None
        else:  # only RAL publishes gaps; BS 6612 stops at class III
            assert answer.startswith("between ") and key == "ral" or answer == f"above {names[-1]}" and key == "uk"
    index = std.class_index(PRESSURES_MMHG)  # the vectorised lookup agrees
    assert [names[k] if k >= 0 else None for k in index] == [std.compression_class(p) for p in PRESSURES_MMHG]


def test_published_one_step_apart_limits_leave_no_gap():
    """French 1 = 10-15, 2 = 15.1-20 at one decimal and British I = 14-17, II = 18-24 in whole mmHg are
    rounding: every pressure from the lowest class up has a class (on main 15.0996 mmHg was "France none")."""
    for key in ("fr", "uk"):
        std = STANDARDS[key]
        first = next(iter(std.classes_mmhg.values()))[0]
        top = list(std.classes_mmhg.values())[-1][1] or 100.0
        inside = PRESSURES_MMHG[(PRESSURES_MMHG >= first) & (PRESSURES_MMHG < top)]
        assert all(std.compression_class(p) is not None for p in inside), key
    fr = STANDARDS["fr"]
    assert fr.compression_class(15.0996) == "2" and fr.compression_class(15.04) == "1"
    assert fr.compression_class(36.0) == "3" and fr.compression_class(36.05) == "4"  # class 4 is "> 36"
    assert fr.compression_class(9.95) == "1" and fr.compression_class(9.94) is None
    uk = STANDARDS["uk"]
    assert uk.compression_class(17.49) == "I" and uk.compression_class(17.5) == "II" and uk.compression_class(35.6) is None
    assert uk.classify(35.6) == "above III"


def test_ral_gaps_are_published_and_named():
    ral = STANDARDS["ral"]
    assert ral.classes_mmhg == {"I": (17.5, 21.5), "II": (22.5, 32.5), "III": (33.5, 46.5), "IV": (48.5, None)}
    assert ral.published_mmhg["I"] == (18.0, 21.0) and ral.resolution_mmhg == 1.0
    assert ral.classify(17.99) == "I"  # main: 17.99 was no class (the design floor of issue 30)
    assert ral.classify(22.0) == "between I and II" and ral.compression_class(22.0) is None
    assert ral.classify(33.0) == "between II and III" and ral.classify(47.0) == "between III and IV"
    assert ral.classify(80.0) == "IV" and ral.classify(10.0) == "below I"
    assert ral.margin_mmhg(22.0) == pytest.approx(-0.5) and ral.margin_mmhg(25.0) == pytest.approx(2.5)
    assert "kPa" in ral.classes_source and "gzg-kompressionsstruempfe.de" in ral.classes_source
    with pytest.raises(InputError, match="overlaps"):
        standards.class_intervals({"a": (10.0, 15.0), "b": (15.0, 20.0)}, 0.1)


def test_one_default_standard_ral():
    assert standards.DEFAULT_STANDARD == "ral"
    assert standards.compression_class(20.0) == "I"  # the default standard's class (main: French 2)


def _profile(heights_mm, pressures_mmhg):
    return {"height_mm": np.asarray(heights_mm, float), "pressure_mmhg": np.asarray(pressures_mmhg, float)}


def test_a_profile_that_rises_above_B_fails_the_sourced_rule_with_its_height_and_ratio():
    """Issue 30's designed stocking: RAL II at B = 27.0 mmHg, 34.0 mmHg at 249 mm, then 8.9 at a zone boundary."""
    z = np.arange(160.0, 320.0, 1.0)
    p = np.where(z <= 249, 27.0 + (34.0 - 27.0) * (z - 160) / (249 - 160), 8.9 + 0.0 * z)
    checks = check_all({"B": 27.0, "C": 18.0}, _profile(z, p))
    ral = checks["ral"]
    assert ral["class_at_B"] == "II" and ral["class_margin_mmhg"] == pytest.approx(4.5)
    top = ral["profile"]["max_above_B"]
    assert top["height_mm"] == 249 and top["pressure_mmhg"] == pytest.approx(34.0)
    assert top["ratio_to_B"] == pytest.approx(34.0 / 27.0)
    rise = ral["profile"]["largest_rise"]
    assert rise["from_height_mm"] == 160 and rise["height_mm"] == 249 and rise["rise_mmhg"] == pytest.approx(7.0)
    (run,) = ral["profile"]["above_class_mm"]  # above class II's 32.5 mmHg
    assert run[0] == pytest.approx(160 + 89 * 5.5 / 7, abs=1.0) and run[1] == 249
    rule = next(r for r in ral["rules"] if r["kind"] == "non_increasing")
    assert rule["checked"] and rule["passed"] is False and rule["status"] == "summary" and "Druckabfall" in rule["source"]
    assert ral["passed"] is False  # the point rule (C 0.67 <= 0.70) passes; the profile does not
    assert all(r["passed"] for r in ral["rules"] if r["kind"] == "max_ratio")
    assert "profile rises to 1.26 x B at 249.0 mm" in standards.verdict_text(ral)
    assert "profile non-increasing" in ral["sourced_rules"][0] and len(ral["sourced_rules"]) == 3
    # the French rules are unsourced: the profile is reported, the verdict not changed by it
    fr = checks["fr"]
    assert fr["profile"]["max_above_B"]["ratio_to_B"] == pytest.approx(34.0 / 27.0)
    assert fr["passed"] is True and fr["sourced_rules"] == [] and "reaches 1.26 x B at 249.0 mm" in standards.verdict_text(fr)
    assert checks["uk"]["passed"] is False  # BS 6612's "must gradually decrease up the leg" (SMTL's summary)


def test_a_falling_profile_passes_and_small_wiggles_are_within_the_tolerance():
    z = np.arange(160.0, 400.0, 0.8)
    p = 27.0 - 10.0 * (z - 160) / 240 + 0.2 * np.sin(z)  # wiggles of 0.4 mmHg: 1.5 % of B, inside 2 %
    ral = ALL_STANDARDS["ral"].check({"B": 27.0, "C": 18.0}, _profile(z, p))
    assert ral["passed"] is True and ral["profile"]["above_class_mm"] == []
    assert 0 < ral["profile"]["largest_rise"]["rise_of_B"] < 0.02
    assert standards.verdict_text(ral).startswith("graduation passes (3 sourced rules")
    # a rise of 3 % of B is not
    p2 = p.copy()
    p2[z > 300] += 0.03 * 27.0 + 0.5
    assert ALL_STANDARDS["ral"].check({"B": 27.0}, _profile(z, p2))["passed"] is False
    # without a profile the rule is listed, not checked
    bare = ALL_STANDARDS["ral"].check({"B": 27.0, "C": 18.0})
    rule = next(r for r in bare["rules"] if r["kind"] == "non_increasing")
    assert rule["checked"] is False and "profile" in rule["note"] and bare["passed"] is True


def test_a_design_target_is_moved_inside_the_published_band_not_the_classification_interval():
    """RAL II is published 23-32 mmHg (classed from 22.5): B = 22.55 mmHg was designed for 22.73, below 23."""
    from compfem.design import class_safe_target, published_margin
    ral, tolerance = ALL_STANDARDS["ral"], 0.005
    moved, reason = class_safe_target(ral, 22.55, tolerance)
    assert moved * (1 - tolerance) >= 23.0 and moved == pytest.approx(23.0 / (1 - 2 * tolerance))
    assert "published lower limit 23 mmHg" in reason and "inside the class" in reason
    assert class_safe_target(ral, 32.2, tolerance)[0] * (1 + tolerance) <= 32.0  # classed II, above the published 32
    assert ral.compression_class(22.73) == "II"  # classification is kept as it was
    assert published_margin(ral, 23.23)["published_text"] == "0.23 mmHg above the published 23"
    assert published_margin(ral, 22.73)["published_text"] == "0.27 mmHg below the published 23"


def test_verdict_digits_match_the_limits_and_every_zones_rise_is_named():
    """A rise to 1.024 x B read "1.02 x B ... fails" (2 % tolerance); a one-height run read "from 218 to 218 mm";
    the calf's own rise was not said beside the ankle's."""
    z = np.arange(130.0, 400.0, 0.5)
    p = np.where(z < 200, 25.0 + 0.6 * (z - 130) / 70, np.where(z < 300, 10.0 + 4.0 * (z - 200) / 100, 9.0))
    profile = {**_profile(z, p), "zones": [("ankle", 100.0, 200.0), ("calf", 200.0, 300.0), ("knee", 300.0, 450.0)]}
    ral = ALL_STANDARDS["ral"].check({"B": 25.0}, profile)
    text = standards.verdict_text(ral)
    assert "profile rises to 1.024 x B at 199.5 mm" in text and "1.02 x B" not in text
    assert "zone calf: rises by 4.0 mmHg (0.16 x B) from 200.0 to 299.5 mm" in text and "zone knee" not in text
    rule = next(r for r in ral["rules"] if r["kind"] == "non_increasing")
    assert [r["zone"] for r in rule["rises"]] == ["ankle", "calf"]
    hint = standards.graduation_hint(ral)
    assert "within a zone of constant P0 the pressure rises with the girth" in hint and "zones of about" in hint
    assert "hint" not in text and hint in standards.verdict_text(ral, hint=True)
    # a run above the class at one height and a pressure just above its top say enough digits
    uk = ALL_STANDARDS["uk"].check({"B": 24.0}, _profile([130, 200, 210], [24.0, 24.52, 20.0]))
    assert "(24.52 mmHg, above class II (17.5-24.5 mmHg) at 200.0 mm)" in standards.verdict_text(uk)
    assert "D 0.704 > 0.70 x B" in standards.verdict_text(ALL_STANDARDS["ral"].check({"B": 25.0, "D": 17.6}))
