"""Hardware abstraction layer: everything the firmware touches goes through these methods.

A board port (``main.py``) and the simulator (``hardware/simulator/sim_hal.py``) subclass
:class:`Hal`. Units: kPa (gauge), mm, deg/s, m/s^2, raw ADC counts, microseconds.
MicroPython-compatible (plain class, no ``typing``).
"""

#: MicroPython's ``time.ticks_us()`` wraps at a port-specific period (2**30 on most ports).
TICKS_PERIOD = 1 << 30


class Hal:
    """Interface of the rig hardware. Every method must return quickly (no blocking)."""

    ticks_period = TICKS_PERIOD

    def ticks_us(self):
        """Free-running microsecond counter that wraps at ``ticks_period``."""
        raise NotImplementedError

    def ticks_diff(self, new, old):
        """Signed difference ``new - old`` of two ``ticks_us`` values, wrap-safe."""
        half = self.ticks_period >> 1
        return ((new - old + half) % self.ticks_period) - half

    def read_pressure_kpa(self, ch):
        """Gauge pressure of channel ``ch`` (0-2) in kPa; None if the sensor gives nothing."""
        raise NotImplementedError

    def set_valve(self, ch, duty):
        """Command the proportional valve of channel ``ch``: ``duty`` in [0, 1] of full scale."""
        raise NotImplementedError

    def vent(self, ch, opened=True):
        """Open (``opened=True``) or close the vent valve of channel ``ch``."""
        raise NotImplementedError

    def read_distance_mm(self):
        """Latest ultrasonic distance in mm, or None when there was no echo."""
        raise NotImplementedError

    def read_imu(self):
        """``((gx, gy, gz) deg/s, (ax, ay, az) m/s^2)`` or None if the IMU does not answer."""
        raise NotImplementedError

    def read_force_raw(self, i):
        """Raw ADC counts (0-4095) of force sensor ``i`` (0-2), or None if it does not answer."""
        raise NotImplementedError

    def uart_read(self):
        """Bytes received since the last call (possibly empty); never blocks."""
        raise NotImplementedError

    def uart_write(self, data):
        """Queue ``data`` for sending to every host; never blocks."""
        raise NotImplementedError

    def uart_read_all(self):
        """``[(source, bytes), ...]`` received per host source; a board has one UART (0)."""
        return [(0, self.uart_read())]

    def uart_reply(self, data, source):
        """Queue a reply for the host on ``source`` only; one UART sends it to its one host."""
        self.uart_write(data)

    def wait_us(self, timeout_us):
        """Idle for at most ``timeout_us`` (may return early when UART data arrives)."""
        raise NotImplementedError
