"""The preview driver: its parameters, validated, from a driver file.

A driver file is TOML with the keys of :class:`PreviewDriver` (SI units); ``preview`` is shipped
(``handling/simulate/drivers/preview.toml``), any path works where a name does. The driver acts
on the steering input (δ of an Ackermann vehicle, σ of a skid steerer) and on the mean speed input
(:mod:`handling.simulate.closed_loop` builds it into the model graph).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import PathError, SpecificationError
from ..inputs import as_float, parse_toml, read_toml
from ..vehicle import SteeringKind


@dataclass(frozen=True)
class PreviewDriver:
    """A path-following driver (pure pursuit with the linear model as its inverse).

    Attributes
    ----------
    name : str
    preview_time : float
        s (> 0): the aim point lies V·T_p ahead on the path ...
    minimum_preview : float
        m (> 0): ... but at least this far.
    steering_gain : float
        Dimensionless (> 0): the commanded steering input per the linear model's steady-state input for the
        aimed curvature, L_eq (1 + K V²) κ (docs/design.md §6).
    steering_time_constant : float
        s (> 0): the first-order lag of the steering system.
    steer_rate_limit : float
        rad/s (> 0): the largest steer rate at the road wheels (Ackermann).
    sigma_rate_limit : float
        1/s (> 0): the largest rate of the skid-steering input σ.
    speed_gain : float
        Dimensionless (≥ 0): mean speed input per m/s of speed error (proportional).
    speed_integral_gain : float
        1/s (≥ 0): mean speed input per m of integrated speed error.
    """

    name: str
    preview_time: float
    minimum_preview: float
    steering_gain: float
    steering_time_constant: float
    steer_rate_limit: float
    sigma_rate_limit: float
    speed_gain: float
    speed_integral_gain: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise SpecificationError(f"driver key 'name': must be a non-empty string, got {self.name!r}")
        for key in ("preview_time", "minimum_preview", "steering_gain", "steering_time_constant",
                    "steer_rate_limit", "sigma_rate_limit", "speed_gain", "speed_integral_gain"):
            value = as_float(getattr(self, key), key, lambda reason, name: SpecificationError(
                f"driver key '{name}': {reason}"))
            strict = key not in ("speed_gain", "speed_integral_gain")
            if value < 0 or (strict and value == 0):
                raise SpecificationError(f"driver key '{key}': must be {'> 0' if strict else '>= 0'}, got {value:g}")
            object.__setattr__(self, key, value)

    def steering_rate_limit(self, kind: SteeringKind) -> float:
        """The rate limit of the steering input of ``kind`` (a SteeringKind): of the steer angle
        (rad/s) where it steers wheels, of σ (1/s) for a skid steerer."""
        return self.steer_rate_limit if kind.steers_wheels else self.sigma_rate_limit


KEYS = tuple(f.name for f in dataclasses.fields(PreviewDriver))


def shipped_drivers() -> list[str]:
    return sorted(p.name[:-5] for p in (resources.files("handling.simulate") / "drivers").iterdir()
                  if p.name.endswith(".toml"))


def load_driver(driver: PreviewDriver | str | os.PathLike[str] = "preview") -> PreviewDriver:
    """A driver: a :class:`PreviewDriver`, a shipped name or a driver file (TOML)."""
    if isinstance(driver, PreviewDriver):
        return driver
    name = str(driver)
    if name in shipped_drivers():
        source = f"shipped:{name}"
        data = parse_toml((resources.files("handling.simulate") / "drivers" / f"{name}.toml").read_text(
            encoding="utf-8"), SpecificationError, "driver file", source)
    else:
        path = Path(name)
        try:
            exists = path.is_file()
        except (OSError, ValueError):  # a name the file system cannot hold (NUL, too long)
            exists = False
        if not exists:
            raise PathError(f"driver file {name!r} cannot be read (no such file); a shipped driver is one of "
                            f"{', '.join(shipped_drivers())}")
        source = str(path)
        data = read_toml(path, SpecificationError, "driver file", unreadable=PathError)
    unknown = sorted(set(data) - set(KEYS))
    missing = [k for k in KEYS if k not in data]
    if unknown or missing:
        raise SpecificationError(f"driver file {source!r}: " + "; ".join(
            ([f"unknown key(s) {', '.join(unknown)}"] if unknown else [])
            + ([f"missing {', '.join(missing)}"] if missing else [])) + f" (keys: {', '.join(KEYS)})")
    try:
        return PreviewDriver(**data)
    except SpecificationError as error:
        raise SpecificationError(f"driver file {source!r}: {error}") from None
