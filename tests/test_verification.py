"""Every case of the analytic verification suite passes (the same code as `slidesim verify`)."""

import json

import pytest
from click.testing import CliRunner

from slidesim.cli import main
from slidesim.verification import CASES


@pytest.mark.parametrize("name", list(CASES))
def test_verification_case_passes(name):
    rows = CASES[name]()
    assert rows
    for row in rows:
        assert row.passed, f"{row.name}: expected {row.expected}, measured {row.measured}, error {row.error} > {row.tolerance}"


def test_verify_cli_json_and_exit_code():
    result = CliRunner().invoke(main, ["verify", "--json", "--case", "static_column",
                                       "--case", "restitution"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["passed"] is True
    assert {"name", "expected", "measured", "error", "tolerance", "passed"} <= set(report["cases"][0])


def test_verify_cli_rejects_unknown_case():
    result = CliRunner().invoke(main, ["verify", "--case", "nope"])
    assert result.exit_code == 2
    assert "unknown case" in result.output
