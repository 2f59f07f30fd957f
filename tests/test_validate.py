"""The generic checks of flutter.casefile.validate: misspelt keys (with the closest valid name,
before any "required" message), physical ranges by field name, unknown keys."""
import re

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


# ------------------------------------------------------- absent keys are reported as absent


def _leaf_paths(data, prefix=()):
    """Paths (keys and list indices) of every non-table value of a parsed case."""
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaf_paths(value, prefix + (key,))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for i, v in enumerate(value):
                yield from _leaf_paths(v, prefix + (key, i))
        else:
            yield prefix + (key,)


def _field(path):
    """Dotted field name of a path as the messages write it: ``modes[4].region``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _without(data, path):
    import copy

    data = copy.deepcopy(data)
    table = data
    for part in path[:-1]:
        table = table[part]
    del table[path[-1]]
    return data


def _present_fields(data):
    return {_field(p) for p in _leaf_paths(data)}


def _bundled():
    import tomllib

    from tests.conftest import ROOT

    return [(p, tomllib.loads(p.read_text())) for p in sorted((ROOT / "cases").rglob("*.toml"))]


BUNDLED = _bundled()
DROPS = [(path, data, leaf) for path, data in BUNDLED for leaf in _leaf_paths(data)]


@pytest.mark.parametrize("path, data, leaf", DROPS, ids=[f"{p.stem}-{_field(k)}" for p, _, k in DROPS])
def test_dropping_a_key_never_calls_a_valid_key_unknown(path, data, leaf):
    """Each key of each bundled case left out in turn: the case loads (the key has a default),
    or one line names the file and says what is missing: the dropped key is reported as
    required, never a valid key that is still there as "not a key"; any key the message calls
    required is indeed absent."""
    from flutter.casefile import parse_case

    reduced = _without(data, leaf)
    try:
        parse_case(reduced, str(path))
    except CaseError as exc:
        message = str(exc)
    else:
        return
    assert "\n" not in message and message.startswith(f"{path}: "), message
    present = _present_fields(reduced)
    for named in re.findall(r"`([^`]+)` is not a key", message):
        assert named not in present, message
    for named in re.findall(r"`([^`]+)` is required", message):
        assert named not in present, message
    dropped = _field(leaf)
    if f"`{dropped}`" in message:
        assert re.search(rf"`{re.escape(dropped)}` (is required|or .* must be given)", message), message


REQUIRED = [("goland", "structure.bending_stiffness_n_m2", 'with `structure.kind` = "beam"'),
            ("goland", "structure.torsion_stiffness_n_m2", 'with `structure.kind` = "beam"'),
            ("goland", "structure.cg_chord_fraction", 'with `structure.kind` = "beam"'),
            ("goland", "flight.densities_kg_m3", ""),
            ("goland", "planform.semispan_m", ""),
            ("cropped_delta", "structure.areal_density_kg_m2", 'with `structure.kind` = "plate"'),
            ("cropped_delta", "response.duration_s", ""),
            ("typical_section", "structure.mass_ratio", 'with `structure.kind` = "typical_section"'),
            ("typical_section", "structure.pitch_frequency_rad_s", 'with `structure.kind` = "typical_section"'),
            ("typical_section", "response.speed_m_s", ""),
            ("cropped_delta", "planform.taper", "")]


def _drop_line(text, dotted):
    """The case text without the line ``key = ...`` of table [section]."""
    section, key = dotted.rsplit(".", 1)
    lines, current, out, dropped = text.splitlines(keepends=True), "", [], 0
    for line in lines:
        header = re.match(r"\s*\[+([^\]]+)\]+", line)
        if header:
            current = header.group(1).strip()
        elif current == section and re.match(rf"\s*{re.escape(key)}\s*=", line):
            dropped += 1
            continue
        out.append(line)
    assert dropped == 1, (dotted, dropped)
    return "".join(out)


@pytest.mark.parametrize("stem, dropped, context", REQUIRED)
def test_a_dropped_required_key_is_named_as_required_by_the_cli(stem, dropped, context, tmp_path, capsys):
    """The issue's case (Goland without `structure.bending_stiffness_n_m2` was reported as an
    unknown `torsion_stiffness_n_m2`) and required keys of other tables and kinds: exit status
    2 and one line "<file>: `<field>` is required <context>"."""
    from tests.conftest import ROOT, run_cli

    case = tmp_path / f"{stem}.toml"
    case.write_text(_drop_line((ROOT / "cases" / f"{stem}.toml").read_text(), dropped))
    code, out, err = run_cli(["flutter", case, "--json", tmp_path / "o.json"], capsys)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    expect = f"flutter-analysis: {case}: `{dropped}` is required" + (f" {context}" if context else "")
    assert lines[0] == expect, lines[0]
    assert not (tmp_path / "o.json").exists()


def test_a_misspelling_of_an_absent_required_key_is_still_named():
    """A key that is no key of the table and resembles the absent one is the likely cause."""
    from flutter.casefile import parse_case

    (path, data), = [(p, d) for p, d in BUNDLED if p.stem == "goland"]
    data = _without(data, ("structure", "bending_stiffness_n_m2"))
    data["structure"]["bending_stifness_n_m2"] = 9.77e6
    with pytest.raises(CaseError, match=r"`structure.bending_stifness_n_m2` is not a key of \[structure\]; "
                                        r"did you mean `bending_stiffness_n_m2`\?$"):
        parse_case(data, str(path))


def test_known_keys_cover_every_key_the_parsers_read(monkeypatch):
    """KNOWN_KEYS (which keeps valid keys from being taken for misspellings) holds every key a
    parser reads or tests, recorded while loading the bundled cases, the malformed suite and
    the documented minimal case, and every key literal of the parsers' source."""
    import tomllib
    from pathlib import Path

    from flutter.casefile import parse_case
    from flutter.casefile import validate
    from tests.conftest import ROOT

    asked = set()
    get, has = Table._get, Table.has

    def record_get(self, key, default):
        asked.add((validate._unindexed(self.path), key))
        return get(self, key, default)

    def record_has(self, key):
        asked.add((validate._unindexed(self.path), key))
        return has(self, key)

    monkeypatch.setattr(Table, "_get", record_get)
    monkeypatch.setattr(Table, "has", record_has)
    texts = [p.read_text(encoding="utf-8", errors="replace") for p in sorted((ROOT / "cases").rglob("*.toml"))]
    texts += [p.read_text(encoding="utf-8", errors="replace") for p in sorted((ROOT / "tests" / "malformed").glob("*.toml"))]
    texts.append(re.search(r"```toml\n(.*?)```", (ROOT / "docs" / "cases.md").read_text(), re.S).group(1))
    for text in texts:
        try:
            parse_case(tomllib.loads(text), "case.toml")
        except (CaseError, tomllib.TOMLDecodeError):
            pass
    missing = sorted((t, k) for t, k in asked if k not in validate.KNOWN_KEYS.get(t, ()))
    assert not missing, missing
    assert {"structure", "flight", "response", "flutter", "approximations"} <= {t for t, _ in asked}
    source = "".join(p.read_text() for p in sorted(Path(validate.__file__).parent.glob("*.py")))
    literals = set(re.findall(r"\.(?:number|integer|string|boolean|numbers|matrix|raw|table|tables|has)\(\"(\w+)\"",
                              source))
    known = {k for keys in validate.KNOWN_KEYS.values() for k in keys}
    assert literals and literals <= known, sorted(literals - known)
