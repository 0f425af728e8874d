"""Sensor processing and calibration on the host (issue 4 item 6).

- :mod:`.imu`: gyro bias at rest, mount levelling, the complementary tilt filter giving the
  paper's bending angle alpha and direction theta;
- :mod:`.distance`: ultrasonic drop-out rejection and distance -> central length L;
- :mod:`.force`: thin-film force-sensor calibration (least squares polynomial, R^2);
- :mod:`.calibration`: all of it as one JSON-serialisable record stored with each run, and
  the per-sample processor the host runs.
"""

from hardware.processing.calibration import RigCalibration, SampleProcessor
from hardware.processing.distance import DistanceFilter, central_length_mm
from hardware.processing.force import ForceCalibration, fit_force_calibration
from hardware.processing.imu import (
    GyroBias,
    TiltFilter,
    estimate_gyro_bias,
    gravity_direction,
    tilt_from_gravity,
)

__all__ = [
    "DistanceFilter",
    "ForceCalibration",
    "GyroBias",
    "RigCalibration",
    "SampleProcessor",
    "TiltFilter",
    "central_length_mm",
    "estimate_gyro_bias",
    "fit_force_calibration",
    "gravity_direction",
    "tilt_from_gravity",
]
