"""The system file's declared schema (orchestrator.schema): the shipped JSON Schema is generated from it and
current, every shipped system file validates against it, wrong ones are refused by it and by the reader."""
import json
import tomllib
from importlib import resources

import pytest

from components.errors import InputError


def test_the_shipped_json_schema_is_generated_from_the_declared_schema():
    from orchestrator.schema import SCHEMA_FILE, schema_text

    assert SCHEMA_FILE.read_text(encoding="utf-8") == schema_text(), (
        "orchestrator/systems/system.schema.json is stale: write orchestrator.schema.schema_text() to it")


def test_every_shipped_system_file_validates():
    import jsonschema

    from orchestrator.schema import json_schema
    from orchestrator.system import shipped_systems

    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for name in shipped_systems():
        raw = tomllib.loads((resources.files("orchestrator.systems") / f"{name}.toml").read_text())
        jsonschema.validate(raw, schema)


WRONG = {
    "a misspelt section": (lambda s: s.replace("[[loads]]", "[[loadz]]", 1), "unknown key 'loadz' (did you mean 'loads'?)"),
    "a misspelt frequency key": (lambda s: s.replace("step = 1.0", "stepp = 1.0"), "unknown key 'stepp' (did you mean 'step'?)"),
    "a misspelt placement key": (lambda s: s.replace("angles_deg = [0.0, 90.0", "angle_deg = [0.0, 90.0"),
                                 "unknown key 'angle_deg' (did you mean 'angles_deg'?)"),
    "two sources for a component": (lambda s: s.replace('model = "car_body"', 'model = "car_body"\nfmu = "car.fmu"'),
                                    "give exactly one of model (built-in), fmu or file"),
    "a misspelt model": (lambda s: s.replace('model = "car_body"', 'model = "car_bdy"'), "(did you mean 'car_body'?)"),
    "a text step": (lambda s: s.replace("step = 1.0", 'step = "1"'), "step = '1': expected a number (not text)"),
}


@pytest.mark.parametrize("case", sorted(WRONG))
def test_a_wrong_system_file_is_refused_by_the_schema_and_the_reader(tmp_path, case):
    import jsonschema

    from orchestrator.schema import json_schema
    from orchestrator.system import load_system

    change, message = WRONG[case]
    text = (resources.files("orchestrator.systems") / "suspension.toml").read_text()
    bad = change(text)
    assert bad != text
    (tmp_path / "s.toml").write_text(bad)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(tomllib.loads(bad), json_schema())
    with pytest.raises(InputError) as err:
        load_system(str(tmp_path / "s.toml"))
    assert message in str(err.value) and str(tmp_path / "s.toml") in str(err.value)


def test_the_schema_documents_every_key_the_reader_takes():
    """Each declared key has a description (editors show it); the reader refuses exactly the undeclared ones."""
    from orchestrator import schema

    def walk(node):
        if isinstance(node, dict):
            for k, v in node.get("properties", {}).items():
                assert v.get("description"), k
                walk(v)
            for key in ("items", "additionalProperties"):
                if isinstance(node.get(key), dict):
                    walk(node[key])

    walk(schema.json_schema())
    assert json.loads(schema.schema_text())["required"] == ["receiver", "connections", "components", "loads"]
