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

    return {
        "wearer": {f.name for f in dataclasses.fields(WearerModel)},
        "assist": {f.name for f in dataclasses.fields(AssistParams)},
        "fusion": {f.name for f in dataclasses.fields(FusionParams)},
        "calibration": {f.name for f in dataclasses.fields(AnglesParams)},
        "balance": {f.name for f in dataclasses.fields(SupportGeometry)},
        "admittance": {f.name for f in dataclasses.fields(AdmittanceParams)},
    }


def test_every_field_is_read_somewhere() -> None:
    src = _package_sources()
    mirrored = _mirrored_params()
    unused = []
    for path, name, _field in _fields(Config):
        section = path.split(".")[0]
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
