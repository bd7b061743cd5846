"""Before/after identity of the campaign layer (issue 25): a tiny sweep (+ submit, status, analyze), study, map
and cross-check give exactly the outputs of the code before the refactor (``golden.json``; how it is made and
regenerated: ``tests/helpers/identity.py``). On a machine other than the golden's (``_platform``) the numbers, which
follow chaotic trajectories, are masked and everything else is compared."""

from __future__ import annotations

import json
import re

import pytest
from helpers.identity import CAMPAIGNS, GOLDEN, PLATFORM_KEY, masked, platform_fingerprint, snapshot

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("name", list(CAMPAIGNS))
def test_a_tiny_campaign_gives_the_outputs_of_the_code_before_the_refactor(name, tmp_path):
    record = json.loads(GOLDEN.read_text())
    golden = record[name]
    now = json.loads(json.dumps(snapshot(tmp_path, [name])[name]))
    assert [c["rc"] for c in now["cli"]] == [c["rc"] for c in golden["cli"]]  # exit codes: on any machine
    if record.get(PLATFORM_KEY) != platform_fingerprint():  # another CPU or build: another draw of every trajectory
        golden, now = masked(golden), masked(now)
    assert now["cli"] == golden["cli"]
    assert sorted(now["files"]) == sorted(golden["files"])
    for path, content in golden["files"].items():
        assert now["files"][path] == content, path


def test_the_masked_comparison_still_sees_words_and_files():
    """Off the golden's machine only numbers are masked (the exit codes are compared before): a changed number
    passes, a changed word or a missing file does not."""
    golden = json.loads(GOLDEN.read_text())["sweep"]
    line = next(i for i, c in enumerate(golden["cli"]) if any(ch.isdigit() for ch in " ".join(c["stdout"])))
    renumbered = json.loads(json.dumps(golden))
    renumbered["cli"][line]["stdout"] = [re.sub(r"\d", "7", t) for t in golden["cli"][line]["stdout"]]
    assert masked(renumbered) == masked(golden)
    reworded = json.loads(json.dumps(golden))
    reworded["cli"][line]["stdout"] = [t.replace("a", "o") for t in golden["cli"][line]["stdout"]]
    assert masked(reworded) != masked(golden)
    one_less = json.loads(json.dumps(golden))
    one_less["files"].pop(min(golden["files"]))
    assert masked(one_less) != masked(golden)
