"""Reading a robot's files: the URDF's numbers and model checked, the body description's values.

`perception.robot` builds the model from these; each function raises a `CollabError` that names
the file (`where`) and says what would be valid.
"""

from __future__ import annotations

import math
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from perception.errors import CollabError

FloatArray = np.ndarray
MAX_BODY_M = 10.0  # [m] a control point or capsule end farther than this from its link is garbage


def number(value: Any, where: str, *, unit: str = "") -> float:
    """A finite TOML number (an integer or a float, not a boolean or a string)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CollabError(f"{where}: expected a number{unit}, got {value!r}")
    try:
        result = float(value)
    except OverflowError:  # an integer beyond the range of a float
        result = math.inf
    if not math.isfinite(result):
        raise CollabError(f"{where}: expected a finite number{unit}, got {value!r}")
    return result


def vec3(value: Any, where: str) -> tuple[float, float, float]:
    """A point of the robot's body in a link's frame, within MAX_BODY_M of the link's origin."""
    if not (isinstance(value, list) and len(value) == 3):
        raise CollabError(f"{where}: expected a list of 3 numbers [m], got {value!r}")
    x, y, z = (number(v, where, unit=" [m]") for v in value)
    if max(abs(x), abs(y), abs(z)) > MAX_BODY_M:
        raise CollabError(
            f"{where}: {[x, y, z]} is more than {MAX_BODY_M:g} m from the link: not on the robot"
        )
    return (x, y, z)


def floats(value: Any, n: int, where: str, *, urdf: str) -> FloatArray:
    """n non-negative finite numbers, one per joint of the URDF named `urdf`."""
    if not (isinstance(value, list) and len(value) == n):
        raise CollabError(
            f"{where}: expected a list of {n} numbers (one per joint of {urdf}), got {value!r}"
        )
    array = np.array([number(v, where) for v in value])
    if np.any(array < 0):
        raise CollabError(f"{where}: expected non-negative finite numbers, got {value!r}")
    return array


def table(data: dict[str, Any], key: str, keys: set[str], where: str) -> dict[str, Any]:
    """The table `key` of data ({} when absent), holding only the given keys."""
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise CollabError(f"{where}: [{key}] must be a table, got {value!r}")
    unknown = set(value) - keys
    if unknown:
        raise CollabError(f"{where}: [{key}] unknown keys {sorted(unknown)}; valid: {sorted(keys)}")
    return value


def entries(data: dict[str, Any], key: str, keys: set[str], where: str) -> list[dict[str, Any]]:
    """The array of tables [[key]] of data, each holding only the given keys and a unique name."""
    value = data.get(key, [])
    if not (isinstance(value, list) and all(isinstance(entry, dict) for entry in value)):
        raise CollabError(f"{where}: {key} must be an array of tables [[{key}]]")
    names: set[str] = set()
    for i, entry in enumerate(value):
        unknown = set(entry) - keys
        if unknown:
            raise CollabError(
                f"{where}: [[{key}]] {i + 1}: unknown keys {sorted(unknown)}; valid: {sorted(keys)}"
            )
        name = entry.get("name")
        if not (isinstance(name, str) and name.strip()):
            raise CollabError(f"{where}: [[{key}]] {i + 1}: needs a name (a string)")
        if name in names:
            raise CollabError(f"{where}: [[{key}]] {i + 1}: the name {name!r} appears twice")
        names.add(name)
    return value


#: The URDF's numeric attributes that make the model, by element, with how many numbers each holds.
URDF_NUMBERS: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "mass": {"value": 1},
    "inertia": {name: 1 for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "limit": {"lower": 1, "upper": 1, "velocity": 1, "effort": 1},
    "dynamics": {"damping": 1, "friction": 1},
}


def check_urdf_numbers(text: str, where: str) -> None:
    """Every number the model is made of is there and finite.

    The URDF parser under pinocchio drops an element it cannot read (a `<mass value="inf"/>`
    makes a massless link) and says so only on the console; this check refuses such a file.
    """
    try:
        root = ElementTree.fromstring(text)
    except (ElementTree.ParseError, ValueError) as exc:
        raise CollabError(f"{where}: not valid XML ({exc})") from exc
    for element in root.iter():
        for attribute, count in URDF_NUMBERS.get(str(element.tag), {}).items():
            value = element.get(attribute)
            if value is None:
                continue
            try:
                numbers = [float(v) for v in value.split()]
            except ValueError:
                numbers = []
            if len(numbers) != count or not all(math.isfinite(v) for v in numbers):
                raise CollabError(
                    f"{where}: <{element.tag} {attribute}={value[:40]!r}>: expected {count} "
                    f"finite number{'s' if count > 1 else ''}"
                )


def check_model(model: pin.Model, where: str) -> None:
    """The URDF describes an arm collab can drive: one-dof joints, finite limits and inertias."""
    if not (model.nq >= 1 and model.nq == model.nv == model.njoints - 1):
        raise CollabError(
            f"{where}: every movable joint must be revolute or prismatic (one dof each); "
            f"the model has {model.njoints - 1} joints, nq = {model.nq}, nv = {model.nv}"
        )
    lower = np.asarray(model.lowerPositionLimit)
    upper = np.asarray(model.upperPositionLimit)
    names = list(model.names[1:])
    for i, name in enumerate(names):
        if not (math.isfinite(lower[i]) and math.isfinite(upper[i]) and lower[i] < upper[i]):
            raise CollabError(
                f"{where}: joint {name}: <limit lower upper> must be finite with lower < upper, "
                f"got {lower[i]} .. {upper[i]}"
            )
        for attribute, limits in (
            ("velocity", model.velocityLimit),
            ("effort", model.effortLimit),
        ):
            if not (math.isfinite(limits[i]) and limits[i] > 0):
                raise CollabError(
                    f"{where}: joint {name}: <limit {attribute}> must be a finite number > 0, "
                    f"got {limits[i]}"
                )
    for i, inertia in enumerate(model.inertias):
        values = np.concatenate([[inertia.mass], inertia.lever, np.ravel(inertia.inertia)])
        if not (np.all(np.isfinite(values)) and inertia.mass >= 0):
            raise CollabError(
                f"{where}: the inertial of the body on joint {model.names[i]} must be finite "
                f"with mass >= 0, got mass {inertia.mass}"
            )
    for placement in model.jointPlacements:
        if not np.all(np.isfinite(placement.homogeneous)):
            raise CollabError(f"{where}: a joint <origin> is not finite")
