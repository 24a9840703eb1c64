"""The package's schemas: one place for every default, and errors that name file and key."""

import copy
import dataclasses
import inspect
import subprocess
from pathlib import Path

import pytest
import yaml
from helpers.workflow import SNAKEMAKE, make_workdir
from jsonschema import Draft202012Validator
from snakemake.utils import update_config, validate

from smpvisco.core import schema
from smpvisco.core.errors import InputError
from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.buckling import BucklingOptions
from smpvisco.fe.holes import recovery_sequence
from smpvisco.fe.mesh import CellGeometry
from smpvisco.fe.newton import SolverOptions
from smpvisco.fe.stepping import SteppingOptions
from smpvisco.mechanics.uniaxial import StepControl

ROOT = Path(__file__).resolve().parents[1]
CONFIG_SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"
MEMBRANE = "/$defs/membrane/properties/"


def workflow_config(*overlays):
    """The config the Snakefile sees: config.yaml, then each --configfile, then validate()."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    for overlay in overlays:
        update_config(config, yaml.safe_load((ROOT / overlay).read_text()))
    validate(config, schema=str(CONFIG_SCHEMA))
    return config


def python_defaults(obj) -> dict:
    if dataclasses.is_dataclass(obj):
        return {f.name: f.default for f in dataclasses.fields(obj)}
    parameters = inspect.signature(obj).parameters.values()
    return {p.name: p.default for p in parameters if p.default is not inspect.Parameter.empty}


# (Python object, schema file, pointers, config path of the section(s) the workflow passes)
OPTIONS = [
    (SteppingOptions, "membrane", [MEMBRANE + "stepping"], [("membrane", "stepping")]),
    (SolverOptions, "membrane", [MEMBRANE + "solver"], [("membrane", "solver")]),
    (BucklingOptions, "membrane", [MEMBRANE + "buckling"], [("membrane", "buckling")]),
    (
        CellGeometry,
        "membrane",
        [MEMBRANE + "geometry", "/$defs/mesh"],
        [("membrane", "geometry"), ("membrane", "mesh")],
    ),
    (StepControl, "step_control", ["/$defs/step_control"], [("recovery", "step_control")]),
    (constitutive_from_material, "membrane", [MEMBRANE + "material"], [("membrane", "material")]),
    (recovery_sequence, "membrane", [MEMBRANE + "recovery_metric"],
     [("membrane", "recovery_metric")]),
]  # fmt: skip


@pytest.mark.parametrize("obj, name, pointers, sections", OPTIONS, ids=lambda x: str(x)[:30])
def test_python_defaults_are_the_schema_defaults_and_what_the_workflow_sees(
    obj, name, pointers, sections
):
    from_schema = {}
    for pointer in pointers:
        from_schema.update(schema.defaults(name, pointer))
    seen = {}
    config = workflow_config()  # no user config: config.yaml alone
    for top, key in sections:
        seen.update(config[top][key])
    python = python_defaults(obj)
    if obj is recovery_sequence:
        python.pop("aspect_reference")  # computed by the driver, not configured
    if obj is constitutive_from_material:
        python.pop("backend")  # compiled or NumPy route: the same numbers, not configured
        python.pop("threads")  # membrane.solver.threads, passed by the driver
    assert python == {k: from_schema[k] for k in python}
    assert python == {k: seen[k] for k in python}
    assert set(from_schema) <= set(python) | {"porosity"}  # porosity sets radius_over_pitch


def test_the_workflow_sees_the_values_it_saw_before_the_schema_held_them():
    """The numbers of config.yaml before its defaults moved into the package's schemas (the
    22 tolerance checks were recorded with them); the Python API had 0.005 / 1.0 / 0.1."""
    membrane = workflow_config()["membrane"]
    assert membrane["stepping"] == {
        "max_strain_increment": 0.01,
        "max_temperature_increment_C": 2.0,
        "max_release_fraction": 0.25,
        "max_hold_fraction": 0.1,
        "first_step_fraction": 0.5,
        "grow": 1.5,
        "cut": 0.5,
        "max_cutbacks": 8,
        "fast_iterations": 4,
        "predictor": "secant",
    }
    assert membrane["geometry"] == {
        "pitch": 1.0,
        "radius_over_pitch": 0.4,
        "porosity": None,
        "thickness_over_pitch": 0.25,
        "ellipticity": 0.0014,
        "ellipse_angle_deg": 0.0,
    }
    assert membrane["mesh"] == {"n_theta": 8, "n_radial": 4, "layers": 1, "radial_growth": 1.0}
    assert membrane["mesh_ci"] == {"n_theta": 4, "n_radial": 2, "layers": 1, "radial_growth": 1.0}
    assert (membrane["mesh_key"], membrane["in_plane"], membrane["recovery_segment"]) == (
        "mesh",
        "fixed",
        "heat",
    )
    assert membrane["solver"]["max_iterations"] == 12 and membrane["solver"]["rtol"] == 1e-8
    assert membrane["material"] == {"prune": True, "k_frozen": 1e-9, "k_relaxed": 1e9}
    ci = workflow_config("tests/config.ci.yaml")
    assert ci["recovery"]["step_control"]["step_factor"] == 2.0
    assert ci["recovery"]["step_control"]["max_strain_step"] == 0.005
    assert ci["membrane"]["mesh_key"] == "mesh_ci"


def _leaves(value, path=()):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _leaves(item, (*path, key))
    else:
        yield path, value


def test_config_yaml_does_not_repeat_a_package_default():
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    sections = {
        ("membrane",): ("membrane", "/$defs/membrane"),
        ("recovery", "step_control"): ("step_control", "/$defs/step_control"),
    }
    repeated = []
    for prefix, (name, pointer) in sections.items():
        node = raw
        for key in prefix:
            node = node.get(key, {})
        filled = schema.validate(
            {"protocol": raw["membrane"]["protocol"]} if name == "membrane" else {},
            name,
            pointer,
            source="defaults",
            defaults=True,
        )
        defaults = dict(_leaves(filled))
        for path, value in _leaves(node):
            if path in defaults and defaults[path] == value and path[0] != "protocol":
                repeated.append(".".join(prefix + path))
    assert repeated == []


@pytest.mark.parametrize(
    "overlay",
    [
        None,
        "tests/config.ci.yaml",
        "tests/config.virtual_wlf.yaml",
        "tests/config.virtual_nafion_paper_dma.yaml",
    ],
)
def test_shipped_configs_validate(overlay):
    config = workflow_config(*([overlay] if overlay else []))
    section = config["membrane"]
    # the package's own validation of the section agrees with the workflow's
    mine = schema.validate(section, "membrane", "/$defs/membrane", source="x", defaults=True)
    assert mine == section


@pytest.mark.parametrize("path", sorted((ROOT / "src/smpvisco/core/schemas").glob("*.yaml")))
def test_package_schemas_are_valid_draft_2020_12(path):
    Draft202012Validator.check_schema(yaml.safe_load(path.read_text()))


# --- the loader ----------------------------------------------------------------------------


def test_errors_name_file_and_key_path(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text("checks:\n  - {name: a}\n")
    with pytest.raises(InputError) as info:
        schema.load_yaml(path, "tolerances")
    assert str(info.value) == f"{path}:checks[0].file: check needs this key"
    path.write_text("checks: [\n")
    with pytest.raises(InputError, match="cannot read YAML"):
        schema.load_yaml(path, "tolerances")


def test_non_finite_numbers_are_refused():
    spec = {"initial_temperature_C": float("nan"), "segments": [{"kind": "hold", "duration_s": 1}]}
    with pytest.raises(InputError, match=r"^f:p\.initial_temperature_C: expected a finite"):
        schema.validate(spec, "protocol", "/$defs/protocol", source="f", prefix=["p"])


def test_defaults_are_copies():
    first = schema.validate({}, "step_control", "/$defs/step_control", source="a", defaults=True)
    first["step_factor"] = 99.0
    again = schema.validate({}, "step_control", "/$defs/step_control", source="a", defaults=True)
    assert again["step_factor"] == 1.0
    section = {
        "protocol": {"initial_temperature_C": 1, "segments": [{"kind": "hold", "duration_s": 1}]}
    }
    filled = schema.validate(section, "membrane", "/$defs/membrane", source="a", defaults=True)
    assert "stepping" not in section and filled["stepping"]["max_strain_increment"] == 0.01


def test_a_field_without_schema_default_fails_at_definition():
    with pytest.raises(TypeError, match="Extra.unknown_option: no default"):

        @dataclasses.dataclass(frozen=True)
        @schema.schema_defaults("step_control", "/$defs/step_control")
        class Extra:
            step_factor: float
            unknown_option: float


def test_format_path():
    assert schema.format_path(["tme", "segments", 3, "duration_s"]) == "tme.segments[3].duration_s"
    assert schema.format_path([0, "a"]) == "[0].a"
    assert schema.format_path([]) == ""


def test_snakemake_reports_the_key_path_of_a_bad_membrane_option():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["membrane"]["stepping"] = {"max_strain_incremnt": 0.01}
    with pytest.raises(Exception, match="max_strain_incremnt") as info:
        validate(copy.deepcopy(config), schema=str(CONFIG_SCHEMA))
    assert "membrane" in str(info.value) + str(info.value.__cause__ or "")


def test_discriminated_one_of_reports_the_selected_branch():
    def problem(segment):
        spec = {"initial_temperature_C": 20, "segments": [segment]}
        with pytest.raises(InputError) as info:
            schema.validate(spec, "protocol", "/$defs/protocol", source="f", prefix=["p"])
        return str(info.value)

    assert problem({"duration_s": 1}) == "f:p.segments[0].kind: segment needs this key"
    assert problem({"kind": "release", "duration_s": 1, "control": "strain"}).startswith(
        "f:p.segments[0].control: a release ends at zero force"
    )
    assert problem({"kind": "temperature_ramp", "rate_C_per_min": 1}) == (
        "f:p.segments[0].temperature_target_C: temperature_ramp segment needs this key"
    )


@pytest.mark.workflow  # starts Snakemake
def test_the_workflow_stops_on_a_bad_protocol_with_key_and_problem(tmp_path):
    """Snakemake's own validate says only that a segment fails its oneOf; the Snakefile runs
    the package's check first."""
    make_workdir(tmp_path, profile=False)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["membrane"]["protocol"]["segments"][6]["duration_s"] = -60.0
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"membrane": config["membrane"]}))
    out = subprocess.run(
        [SNAKEMAKE, "-n", "--configfile", "bad.yaml"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode != 0
    message = "config.yaml:membrane:protocol.segments[6].duration_s: must be >= 0, got -60.0"
    assert message in out.stdout + out.stderr
