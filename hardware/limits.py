"""The rig's limits, defined once: plans, the host link, the simulator and the firmware use them.

MicroPython-compatible (plain constants): the firmware's config imports this file too.
Pressures in kPa (gauge), rates in Hz, times in ms.

``max_kpa`` means one thing everywhere: the highest pressure the component that holds it lets
a channel be commanded to. The firmware's ``max_kpa`` (``rig simulate --max-kpa``) is the
device's hard limit; a run's ``max_kpa`` (``rig run --max-kpa``) is the plan's top set-point
and the host's limit for that run, and must not exceed the device's (checked at the
handshake). Both lie in ``[MIN_MAX_KPA, CEILING_KPA]``.
"""

#: No pasoro component accepts a pressure limit above this (the paper's law is fitted to
#: about 66 kPa; silicone FAEs burst well below 200 kPa).
CEILING_KPA = 200.0
#: Below this a limit cannot hold a step of the pressure sensors' resolution.
MIN_MAX_KPA = 1.0
#: The firmware's limit after boot.
DEVICE_MAX_KPA = 60.0
#: A run's top set-point when none is given.
PLAN_MAX_KPA = 30.0
#: The device latches and vents above ``max_kpa`` plus this margin.
OVERPRESSURE_MARGIN_KPA = 5.0
#: Highest SAMPLE rate of the firmware, and its rate after boot.
MAX_SAMPLE_RATE_HZ = 1000
BOOT_SAMPLE_RATE_HZ = 200
#: Slew-rate limit of the reference and the valve command.
SLEW_KPA_PER_S = 100.0
MIN_SLEW_KPA_PER_S = 0.1
MAX_SLEW_KPA_PER_S = 1.0e5
#: The device vents after this long without a valid frame from its controller.
HEARTBEAT_TIMEOUT_MS = 500
#: A robot's central length at rest, mm (the ultrasonic sensor reads 20 to 400 mm).
MIN_LENGTH_MM = 1.0
MAX_LENGTH_MM = 1000.0
