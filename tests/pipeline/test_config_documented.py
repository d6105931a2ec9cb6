"""Every config field is documented (unit, None/zero meaning, typical value) and read by some code.

After mne-bids-pipeline's ``test_documented.py``: a field nobody documents or nobody reads fails here.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Iterator
from pathlib import Path

from pydantic import BaseModel

import imupipe
from imupipe.config import Config

PACKAGE = Path(imupipe.__file__).parent


def _fields(model: type[BaseModel], prefix: str = "") -> Iterator[tuple[str, str, object]]:
    for name, field in model.model_fields.items():
        default = field.get_default(call_default_factory=True)
        yield f"{prefix}{name}", name, field
        if isinstance(default, BaseModel):
            yield from _fields(type(default), f"{prefix}{name}.")


def _allows_none(annotation: object) -> bool:
    return type(None) in typing.get_args(annotation) or isinstance(annotation, types.NoneType)


def test_every_field_is_documented() -> None:
    problems = []
    for path, _name, field in _fields(Config):
        desc = field.description or ""  # type: ignore[attr-defined]
        if not re.match(r"^\[[^\]]+\] \S", desc):
            problems.append(f"{path}: description must start with its unit in brackets, e.g. '[Hz] ...'")
        if not field.examples:  # type: ignore[attr-defined]
            problems.append(f"{path}: no typical value (examples=[...])")
        if _allows_none(field.annotation) and "None" not in desc:  # type: ignore[attr-defined]
            problems.append(f"{path}: may be None but the description does not say what None means")
        lower = [m for m in field.metadata if getattr(m, "ge", None) == 0]  # type: ignore[attr-defined]
        if lower and "0" not in desc:
            problems.append(f"{path}: may be 0 but the description does not say what 0 means")
    assert not problems, "\n".join(problems)


def _package_sources() -> str:
    return "\n".join(
        p.read_text() for p in PACKAGE.rglob("*.py") if "config" not in p.relative_to(PACKAGE).parts
    )


def _mirrored_params() -> dict[str, set[str]]:
    """Sections passed whole to a library parameter class (``params_from``): its field names count as read."""
    from imupipe.balance.admittance import AdmittanceParams
    from imupipe.balance.assist import AssistParams
    from imupipe.balance.transparency import WearerModel
    from imupipe.balance.zmp import SupportGeometry
    from imupipe.fusion.params import FusionParams
    from imupipe.kinematics.params import AnglesParams
    from imupipe.vhc.fit import VhcParams

    return {
        "wearer": {f.name for f in dataclasses.fields(WearerModel)},
        "assist": {f.name for f in dataclasses.fields(AssistParams)},
        "fusion": {f.name for f in dataclasses.fields(FusionParams)},
        "calibration": {f.name for f in dataclasses.fields(AnglesParams)},
        "vhc": {f.name for f in dataclasses.fields(VhcParams)},
        "balance": {f.name for f in dataclasses.fields(SupportGeometry)},
        "admittance": {f.name for f in dataclasses.fields(AdmittanceParams)},
    }


def _selected_params() -> dict[str, set[str]]:
    """Fields of a section read whole into a library object by ``select_params`` (their names, prefixed)."""
    from imupipe.control.constraint_choice import FeasibleSettings, OrbitStart

    return {
        "control": {f"feasible_{f.name}" for f in dataclasses.fields(FeasibleSettings)}
        | {f.name for f in dataclasses.fields(OrbitStart)}
    }


def test_every_field_is_read_somewhere() -> None:
    src = _package_sources()
    mirrored = _mirrored_params()
    selected = _selected_params()
    unused = []
    for path, name, _field in _fields(Config):
        section = path.split(".")[0]
        if name in selected.get(section, ()) and path.count(".") == 1:
            continue
        if section in mirrored and "." in path:
            if name not in mirrored[section]:
                unused.append(f"{path}: not a field of the library parameters it is passed to")
            continue
        if not re.search(rf"\.{re.escape(name)}\b", src):
            unused.append(f"{path}: no code reads '.{name}'")
    assert not unused, "\n".join(unused)


def test_mirrored_defaults_equal_the_library_defaults() -> None:
    from imupipe.fusion.params import FusionParams
    from imupipe.kinematics.params import AnglesParams
    from imupipe.pipeline.params import params_from

    cfg = Config()
    assert params_from(cfg.fusion, FusionParams) == FusionParams()
    assert params_from(cfg.calibration, AnglesParams) == AnglesParams()
    # and the config exposes every library parameter
    assert set(cfg.fusion.model_dump()) == {f.name for f in dataclasses.fields(FusionParams)}
    assert set(cfg.calibration.model_dump()) == {f.name for f in dataclasses.fields(AnglesParams)}
    from imupipe.balance.admittance import AdmittanceParams
    from imupipe.balance.zmp import SupportGeometry

    assert params_from(cfg.balance, SupportGeometry) == SupportGeometry()
    assert params_from(cfg.admittance, AdmittanceParams) == AdmittanceParams()


def test_interaction_sections_build_their_library_parameters() -> None:
    """[wearer] and [assist] are passed whole (params_from): every library field is exposed, none is extra."""
    from imupipe.balance.assist import AssistParams
    from imupipe.balance.transparency import WearerModel
    from imupipe.pipeline.params import params_from

    cfg = Config()
    assert set(cfg.wearer.model_dump()) == {f.name for f in dataclasses.fields(WearerModel)}
    assert set(cfg.assist.model_dump()) == {f.name for f in dataclasses.fields(AssistParams)}
    assert params_from(cfg.wearer, WearerModel).share == cfg.wearer.share
    assert params_from(cfg.assist, AssistParams).inertia_kg_m2 == cfg.assist.inertia_kg_m2


# ----- one source per parameter ---------------------------------------------------------------------------------
def _library_defaults() -> dict[str, dict[str, object]]:
    """Per config section, the library's default of each parameter the section mirrors (config name -> value):
    the dataclass fields of the same name, or a function's keyword default under the name it passes."""
    import inspect

    from imupipe.balance.admittance import AdmittanceParams
    from imupipe.balance.assist import AssistParams
    from imupipe.balance.transparency import AssistedSimParams, WearerModel, beta_sweep
    from imupipe.balance.zmp import SupportGeometry
    from imupipe.control.synthesis import build_controller_problem
    from imupipe.fusion.params import FusionParams
    from imupipe.kinematics.params import AnglesParams
    from imupipe.motion.generator import GeneratorParams, choose_generator
    from imupipe.motion.params import PhaseParams
    from imupipe.quality.params import QualityParams
    from imupipe.simulation import SimulationOptions, simulate_perturbed
    from imupipe.vhc.fit import VhcParams

    def of(*classes: type) -> dict[str, object]:
        return {f.name: getattr(cls(), f.name) for cls in classes for f in dataclasses.fields(cls)}

    def keyword(func: object, **names: str) -> dict[str, object]:
        params = inspect.signature(func).parameters  # type: ignore[arg-type]
        return {config: params[lib].default for config, lib in names.items()}

    sim = of(SimulationOptions)
    return {
        "fusion": of(FusionParams),
        "calibration": of(AnglesParams),
        "quality": of(QualityParams),
        "motion": {
            **of(PhaseParams),
            **of(GeneratorParams),
            **keyword(choose_generator, generator="generator"),
        },
        "vhc": of(VhcParams),
        "balance": of(SupportGeometry),
        "admittance": of(AdmittanceParams),
        "wearer": of(WearerModel),
        "assist": of(AssistParams),
        "transparency": {**of(AssistedSimParams), **keyword(beta_sweep, betas="betas")},
        "control": keyword(
            build_controller_problem,
            n_grid="table_points",
            riccati_tol="tol",
            torque_limit_nm="torque_limit_nm",
        ),
        "simulation": {
            **{k: sim[k] for k in ("periods", "control_rate_hz", "seed")},
            **keyword(simulate_perturbed, mass_mismatch="mass_mismatch"),
        },
    }


#: Config fields whose library counterpart has another default, (config, library). On purpose: the run simulates
#: an exoskeleton's sampled loop, the library the law itself. Still declared twice (issue 16, after l16c): the
#: run's wearer, assist gains and transparency inner loop were tuned for the human model, the library's are
#: generic; one source for them changes either the demo's interaction files or the library's behaviour.
DIFFERENT_ON_PURPOSE = {
    "simulation.mode": ("sampled", "continuous"),
    "wearer.share": (0.4, 0.3),
    "assist.inertia_kg_m2": (5.0, 0.0),
    "assist.damping_pos_nms": (100.0, 20.0),
    "assist.damping_neg_nms": (100.0, 20.0),
    "assist.stiffness_pos_nm": (500.0, 200.0),
    "assist.stiffness_neg_nm": (500.0, 200.0),
    "assist.max_share": (2.0, float("inf")),
    "transparency.bandwidth_rad_s": (20.0, 0.0),
    "transparency.dt_s": (0.004, 0.002),
}


def test_every_field_has_a_default_a_unit_and_a_meaning() -> None:
    """Every key of a run's config can be left out (a default), and says its unit and what it is in words."""
    problems = []
    for path, _name, field in _fields(Config):
        if field.is_required():  # type: ignore[attr-defined]
            problems.append(f"{path}: no default")
        desc = field.description or ""  # type: ignore[attr-defined]
        meaning = re.sub(r"^\[[^\]]+\]", "", desc).split()
        if len(meaning) < 2:
            problems.append(f"{path}: the description says too little after the unit: {desc!r}")
    assert not problems, "\n".join(problems)


def test_every_config_default_is_the_library_default() -> None:
    """A mirrored parameter's default in the schema equals the library's (read from it, so they cannot drift)."""
    cfg = Config()
    problems, checked = [], {}
    for section, library in _library_defaults().items():
        values = getattr(cfg, section)
        checked[section] = 0
        for name in type(values).model_fields:
            path = f"{section}.{name}"
            if name not in library:
                continue
            got, want = getattr(values, name), library[name]
            got = tuple(got) if isinstance(got, list) else got
            want = tuple(want) if isinstance(want, list) else want
            checked[section] += 1
            if path in DIFFERENT_ON_PURPOSE:
                assert (got, want) == DIFFERENT_ON_PURPOSE[path], path
            elif got != want:
                problems.append(f"{path}: config default {got!r}, library default {want!r}")
    assert not problems, "\n".join(problems)
    # no mapping is vacuous: each section shares at least one parameter with its library object
    assert all(checked.values()), checked


def test_the_vhc_motion_and_control_sections_build_the_library_objects() -> None:
    """The helpers the stages call map every field: a changed key reaches the library object."""
    from imupipe.control.constraint_choice import FeasibleSettings, OrbitStart
    from imupipe.pipeline.params import generator_params, params_from, select_params
    from imupipe.vhc.fit import VhcParams

    cfg = Config.model_validate(
        {
            "vhc": {"degree": 5, "constrain_rest_poses": True, "rest_window_s": 0.4},
            "motion": {"reversal_k": 3.0, "min_snr": 7.0},
            "control": {"theta0_rad": -1.0, "thetadot0_rad_s": 0.2, "feasible_min_rate_fraction": 0.3},
        }
    )
    assert params_from(cfg.vhc, VhcParams) == VhcParams(5, True, 0.4)
    gen = generator_params(cfg)
    assert (gen.reversal_k, gen.min_snr, gen.degree) == (3.0, 7.0, 5)
    assert select_params(cfg.control, OrbitStart) == OrbitStart(-1.0, 0.2, False)
    feasible = select_params(cfg.control, FeasibleSettings, "feasible_")
    assert feasible.min_rate_fraction == 0.3 and feasible.alpha_margin == cfg.control.feasible_alpha_margin


def test_select_params_names_a_field_the_section_lacks() -> None:
    import pytest

    from imupipe.control.constraint_choice import FeasibleSettings
    from imupipe.pipeline.params import select_params

    with pytest.raises(TypeError, match="feasible_degree"):
        select_params(Config().vhc, FeasibleSettings, "feasible_")


def test_signature_default_refuses_a_parameter_without_one() -> None:
    import pytest

    from imupipe.config._base import signature_default

    def f(a: float, b: float = 2.0) -> float:
        return a + b

    assert signature_default(f, "b") == 2.0
    with pytest.raises(TypeError, match="no default"):
        signature_default(f, "a")
