"""SPEC §6.3: Z-number scene description on hand-made inputs."""

import json

import pytest

from granvid.errors import FormatError, ParameterError, SourceError
from granvid.recognize import Region, ZRules, describe_frame, window_scores


def test_certainty_terms_and_categories_by_fuzzy_or():
    rules = ZRules.load()
    assert [rules.term(s) for s in (0.95, 0.9, 0.8, 0.6, 0.2)] == [
        "very likely", "very likely", "likely", "somewhat likely", "unlikely"]  # fmt: skip
    mu = rules.memberships({"chair": 0.8, "sofa": 0.6, "car": 0.3})
    assert mu["furniture"] == 0.8 and mu["transport"] == 0.3 and mu["animal"] == 0.0
    with pytest.raises(ParameterError, match=r"\[0, 1\]"):
        rules.term(1.5)


def test_scenes_by_and_or_not():
    rules = ZRules.load()
    z, phrase = rules.scene(rules.memberships({"car": 0.95}))
    assert (z.value, z.term, phrase) == ("street", "very likely", "on a street")
    z, _ = rules.scene(rules.memberships({"motorbike": 0.8, "bus": 0.6}))  # OR = max
    assert (z.value, z.score) == ("street", 0.8)
    z, _ = rules.scene(rules.memberships({"kite": 0.9, "car": 0.3}))  # sky = min(0.9, 1 − 0.3)
    assert (z.value, z.score) == ("sky", pytest.approx(0.7))
    z, _ = rules.scene(rules.memberships({"chair": 0.8}))
    assert (z.value, z.term) == ("indoor", "likely")
    z, phrase = rules.scene(rules.memberships({"person": 0.99}))  # no scene rule: the default
    assert (z.value, z.term, phrase) == ("outdoor", "very likely", "outdoors")


def test_frame_description_and_sentences():
    d = describe_frame([Region("person", 0.92), Region("bicycle", 0.7, moving=False),
                        Region("tripod", 0.9)])  # fmt: skip
    assert str(d["scene"]) == "(street, somewhat likely)"
    assert [str(r["z"]) for r in d["regions"]] == [
        "(person, very likely)", "(two wheeler, somewhat likely)", "None"]  # fmt: skip
    assert d["sentences"] == [
        "a person is very likely moving on a street",
        "a two wheeler is somewhat likely standing on a street",
    ]


def test_windowed_z_numbers():
    frames = [{"car": 0.9}, {"car": 0.7}, {"car": 0.8}, {"dog": 0.6}]
    z = window_scores(frames)
    assert z["transport"].score == pytest.approx(0.6)  # mean 0.8 × 3 of 4 frames
    assert z["transport"].term == "somewhat likely"
    assert z["animal"].score == pytest.approx(0.15) and z["animal"].term == "unlikely"
    assert set(z) == {"transport", "animal"}
    with pytest.raises(ParameterError):
        window_scores([])


def test_a_users_rule_file_and_bad_ones(tmp_path):
    doc = {"certainty": [[0.8, "sure"], [0.0, "doubtful"]],
           "categories": {"cyclist": {"labels": ["bicycle"]}},
           "scenes": [{"scene": "cycle lane", "rule": "cyclist"}]}  # fmt: skip
    p = tmp_path / "mine.json"
    p.write_text(json.dumps(doc))
    rules = ZRules.load(p)
    d = describe_frame([Region("bicycle", 0.85)], rules)
    assert str(d["scene"]) == "(cycle lane, sure)"
    assert d["sentences"] == ["a cyclist is sure moving in the cycle lane"]
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(FormatError, match="not JSON"):
        ZRules.load(bad)
    doc["scenes"] = [{"scene": "x", "rule": {"xor": ["cyclist"]}}]
    bad.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="unknown operator 'xor'"):
        ZRules.load(bad)
    doc["scenes"] = [{"scene": "x", "rule": "boat"}]
    bad.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="unknown category 'boat'"):
        ZRules.load(bad)
    bad.write_text(json.dumps({"categories": {}}))
    with pytest.raises(FormatError, match="not a Z-number rule file"):
        ZRules.load(bad)
    with pytest.raises(SourceError):
        ZRules.load(tmp_path / "missing.json")
