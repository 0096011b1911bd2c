"""The contact calibration file: round trip, and errors that say what to fix."""

from __future__ import annotations

import pytest

from perception.contact_calibration import ContactCalibration
from perception.errors import CollabError
from perception.friction import FrictionModel

CALIBRATION = ContactCalibration(
    robot="lwr4",
    gain_1_s=300.0,
    thresholds_nm=(0.8, 3.0, 1.1, 1.1, 0.22, 0.12, 0.18),
    free_motion_max_nm=(0.4, 1.5, 0.5, 0.6, 0.11, 0.06, 0.09),
    friction=FrictionModel(
        viscous_nm_s_rad=(0.9, 1.1, 0.55, 0.7, 0.3, 0.2, 0.2),
        coulomb_nm=(1.5, 1.4, 1.0, 1.0, 0.5, 0.3, 0.3),
    ),
    source='a "quoted" note',
)


def test_the_file_round_trips() -> None:
    text = CALIBRATION.to_toml()
    assert ContactCalibration.from_toml(text, where="x.toml") == CALIBRATION
    assert "[friction]" in text and "format = 1" in text


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("format = 1", "format = 2"), "format = 2 is not supported; this collab reads format = 1"),
        (("gain_1_s = 300.0", "gain = 300.0"), "unknown key(s) ['gain']; valid keys: "),
        (("gain_1_s = 300.0", "gain_1_s = -3.0"), "gain_1_s: expected a number > 0 [1/s]"),
        (("thresholds_nm = [0.8,", "thresholds_nm = [-0.8,"), "thresholds_nm: expected one"),
        (("thresholds_nm = [0.8, ", "thresholds_nm = ["), "thresholds_nm has 6 joints but"),
        (("[friction]", "[friktion]"), "unknown key(s) ['friktion']"),
        (("coulomb_nm = [1.5,", "coulomb_nm = ['a',"), "coulomb_nm must be a list of numbers"),
        (('robot = "lwr4"', "robot = 4"), "robot has the wrong type (4)"),
        (("format = 1", "format = "), "not valid TOML"),
    ],
)
def test_a_bad_file_is_a_clear_error(edit: tuple[str, str], message: str) -> None:
    old, new = edit
    text = CALIBRATION.to_toml()
    assert old in text
    with pytest.raises(CollabError) as error:
        ContactCalibration.from_toml(text.replace(old, new, 1), where="cal.toml")
    assert str(error.value).startswith("cal.toml")  # the file is named
    assert message in str(error.value)
