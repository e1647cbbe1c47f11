from slidesim import verification
from slidesim import verification_loads as verification_cases


def test_buoyancy_case_passes_and_is_registered():
    assert verification.CASES["buoyancy"] is verification_cases.case_buoyancy
    assert "slip_weakening" in verification.CASES
    rows = verification_cases.case_buoyancy()
    assert all(r.passed for r in rows), rows
