"""Loading YAML into typed, validated configuration objects.

Every configuration model derives from :class:`Model`, which forbids unknown keys and freezes
the object. :func:`load_yaml` turns any validation failure into one :class:`ConfigError` line
that names the field (dotted path) and the offending value.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

from dampath.errors import ConfigError

T = TypeVar("T", bound="Model")


class Model(pydantic.BaseModel):
    """Base of the configuration models: unknown keys are errors, objects are immutable."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping at the top of a YAML file, or a ConfigError naming the file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"cannot read {str(path)!r}: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top, got {type(data).__name__}")
    return data


def validate(cls: type[T], data: dict[str, Any], source: str) -> T:
    """``cls`` built from ``data``; a failure becomes one ConfigError line."""
    try:
        return cls.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ConfigError(f"{source}: {describe(exc)}") from None


def describe(exc: pydantic.ValidationError) -> str:
    """The first validation error as 'field a.b: message (got value)'."""
    error = exc.errors()[0]
    field = ".".join(str(part) for part in error["loc"]) or "(top level)"
    if error["type"] == "extra_forbidden":
        return f"unknown field {field!r}"
    if error["type"] == "missing":
        return f"missing field {field!r}"
    message = error["msg"].removeprefix("Value error, ")
    return f"field {field!r}: {message} (got {error['input']!r})"
