"""Inference gives the same structures as the code before it became step functions (saved fixtures)."""

import json

import pytest

from tests.ttm.structure_cases import FIXTURE, cases, digest, structure_document

SAVED = json.loads(FIXTURE.read_text())


@pytest.fixture(scope="module")
def current():
    return {name: structure_document(model, params) for name, model, params in cases()}


def test_every_saved_case_is_computed(current):
    missing = set(SAVED["hashes"]) - set(current)
    # the real bimacs takes live outside the repository; everything else must be there
    assert missing <= {n for n in SAVED["hashes"] if n.startswith("bimacs_cereals/")}
    assert len(current) >= 200


def test_structures_are_bit_identical(current):
    changed = sorted(n for n, doc in current.items() if SAVED["hashes"].get(n) != digest(doc))
    assert changed == []


@pytest.mark.parametrize("name", sorted(SAVED["structures"]))
def test_full_structures_are_identical(current, name):
    assert current[name] == SAVED["structures"][name]
