"""Before/after identity of the campaign layer (issue 25): a tiny sweep (+ submit, status, analyze), study, map
and cross-check give exactly the outputs of the code before the refactor (``golden.json``; how it is made and
regenerated: ``tests/helpers/identity.py``)."""

from __future__ import annotations

import json

import pytest
from helpers.identity import CAMPAIGNS, GOLDEN, snapshot

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("name", list(CAMPAIGNS))
def test_a_tiny_campaign_gives_the_outputs_of_the_code_before_the_refactor(name, tmp_path):
    golden = json.loads(GOLDEN.read_text())[name]
    now = json.loads(json.dumps(snapshot(tmp_path, [name])[name]))
    assert now["cli"] == golden["cli"]
    assert sorted(now["files"]) == sorted(golden["files"])
    for path, content in golden["files"].items():
        assert now["files"][path] == content, path
