"""plan.json's package versions (planner/outputs/export.py): read from the METADATA header, the
same text as importlib.metadata's own (email-parsed) version of every installed distribution."""

from importlib import metadata

from planner.outputs.export import _version, versions


def test_header_version_is_importlib_metadatas_for_every_installed_distribution():
    dists = list(metadata.distributions())
    assert len(dists) > 20
    for d in dists:
        assert _version(d) == d.version, d.metadata["Name"]


def test_versions_of_plan_json():
    v = versions()
    for pkg, got in v.items():
        try:
            want = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            want = None
        assert got == want, pkg
    assert v["numpy"] is not None and v["sixr-planner"] is not None
