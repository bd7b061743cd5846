"""A run folder's recorded spec is read with the values it ran with: a field added later takes its legacy value."""

from __future__ import annotations

import json
from pathlib import Path

from helpers.manifests import manifest_view

from shakerdeck.campaigns.plan import same_resolved_spec
from shakerdeck.deck.render import generate
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, recorded_spec, with_overrides

TINY = examples_dir() / "tiny.toml"


def _strip_integrator(manifest: Path) -> None:
    """Make ``manifest`` look like one written before ``[run] integrator`` existed."""
    m = json.loads(manifest.read_text())
    del m["spec"]["run"]["integrator"]
    manifest.write_text(json.dumps(m))


def test_a_manifest_from_before_the_fused_fix_reads_as_stock(tmp_path: Path) -> None:
    spec = load_spec(TINY)
    assert spec.run.integrator == "fused"  # today's default
    rundir = generate(with_overrides(spec, {"integrator": "stock"}), tmp_path / "r")
    _strip_integrator(rundir / "manifest.json")
    recorded = manifest_view(rundir)["spec"]
    assert recorded_spec(recorded).run.integrator == "stock"
    # the old sweep is the stock-fix sweep, never today's fused default
    assert same_resolved_spec(rundir / "manifest.json", with_overrides(spec, {"integrator": "stock"}))
    assert not same_resolved_spec(rundir / "manifest.json", spec)


def test_a_recorded_field_wins_over_its_legacy_value(tmp_path: Path) -> None:
    rundir = generate(load_spec(TINY), tmp_path / "r")
    recorded = manifest_view(rundir)["spec"]
    assert recorded["run"]["integrator"] == "fused"
    assert recorded_spec(recorded).run.integrator == "fused"
    assert same_resolved_spec(rundir / "manifest.json", load_spec(TINY))
