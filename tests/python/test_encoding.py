"""roel.Encoding: POET's terrain encoding constructed, mutated and serialized."""
import json

import pytest

import roel


def test_presets_and_names():
    assert roel.Encoding.flat() == roel.Encoding("flat") == roel.Encoding()
    assert roel.Encoding.normal() == roel.Encoding("normal")
    assert roel.Encoding.hardcore() != roel.Encoding.normal()
    assert isinstance(roel.Encoding.out_of_sample().name, str)


def test_json_round_trip_and_dict():
    e = roel.Encoding.hardcore()
    assert roel.Encoding.from_json(e.to_json()) == e
    assert roel.Encoding(e.to_dict()) == e
    assert roel.Encoding(json.loads(e.to_json())) == e
    assert "roel.Encoding(" in repr(e)


def test_mutation_is_deterministic_per_seed_and_always_changes_something():
    parent = roel.Encoding.flat()
    a, b = parent.mutate(1), parent.mutate(1)
    assert a == b and a != parent
    assert any(parent.mutate(s) != a for s in range(2, 8))  # the seed matters
    bounded = [parent.mutate(s, {"max_ground_roughness": 0.5}).to_dict()["ground_roughness"] for s in range(20)]
    assert max(bounded) <= 0.5


def test_distance_is_poets_encoding_distance():
    e = roel.Encoding.flat()
    assert e.distance(e) == 0
    assert e.distance(roel.Encoding({"ground_roughness": 3})) == pytest.approx(3)


def test_bad_encodings_and_bounds_raise_roel_error():
    with pytest.raises(roel.Error, match="ground_roughness"):
        roel.Encoding({"ground_roughness": -1})
    with pytest.raises(roel.Error, match="mountains"):
        roel.Encoding({"mountains": 1})
    with pytest.raises(roel.Error, match="max_pit_gap"):
        roel.Encoding.flat().mutate(0, {"max_pit_gap": 100})
