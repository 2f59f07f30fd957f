"""The generic checks of flutter.casefile.validate: misspelt keys (with the closest valid name,
before any "required" message), physical ranges by field name, unknown keys."""
import pytest

from flutter.casefile.validate import PHYSICAL_RANGES, CaseError, Table


def parse_like_a_new_section(data):
    """A section as another module would write it: one of two keys required, one optional."""
    t = Table(data, "flight", "case.toml")
    if not (t.has("densities_kg_m3") or t.has("altitudes_m")):
        raise t.error("densities_kg_m3", "or `flight.altitudes_m` must be given")
    values = t.numbers("altitudes_m") if t.has("altitudes_m") else t.numbers("densities_kg_m3")
    n = t.integer("n_speeds", 50, low=2)
    t.finish()
    return values, n


def test_a_misspelt_key_is_named_before_the_required_message():
    with pytest.raises(CaseError, match=r"^case.toml: `flight.altitudes` is not a key of \[flight\]; "
                                        r"did you mean `altitudes_m`\?$"):
        parse_like_a_new_section({"altitudes": [0.0, 3000.0]})


def test_a_misspelt_optional_key_is_named_at_finish():
    with pytest.raises(CaseError, match=r"`flight.n_speed` is not a key of \[flight\]; did you mean `n_speeds`\?"):
        parse_like_a_new_section({"densities_kg_m3": [1.225], "n_speed": 10})


def test_an_unknown_key_without_a_close_name_lists_the_valid_keys():
    with pytest.raises(CaseError, match=r"`flight.colour` is not a key of \[flight\]; valid keys: "
                                        r"altitudes_m, densities_kg_m3, n_speeds$"):
        parse_like_a_new_section({"densities_kg_m3": [1.225], "colour": "red"})


def test_a_misspelt_key_in_a_nested_table_is_found_from_its_parent():
    top = Table({"structure": {"damping": {"structural_dampin": 0.02}}}, "", "case.toml")
    damping = top.table("structure").table("damping")
    damping.has("structural_damping")
    found = top.misspelling()
    assert found is not None and "`structure.damping.structural_dampin` is not a key of [structure.damping]" in str(found)
    assert "did you mean `structural_damping`?" in str(found)


def test_indices_are_dropped_from_the_table_name():
    t = Table({"modes": [{"name": "a", "term": []}]}, "", "case.toml")
    mode = t.tables("modes")[0]
    mode.string("name")
    with pytest.raises(CaseError, match=r"`modes\[0\].term` is not a key of \[modes\]; did you mean `terms`\?"):
        mode.raw("terms")


def test_physical_ranges_apply_to_every_reader_of_a_field():
    t = Table({"densities_kg_m3": [1.225, 1e300], "n_speeds": 10**9}, "flight", "case.toml")
    with pytest.raises(CaseError, match=r"`flight.densities_kg_m3` must be in \[1e-06, 2000\] .*got 1e\+300"):
        t.numbers("densities_kg_m3")
    with pytest.raises(CaseError, match=r"`flight.n_speeds` must be in \[2, 100000000\] .*got 1000000000$"):
        t.integer("n_speeds")
    assert PHYSICAL_RANGES["aero.phi_exponent"] == (1, 15)   # what aero.transfer accepts
